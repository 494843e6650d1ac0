// Replay training: a fresh learner fed a bag's trajectory windows, without
// sims.
//
// The bag (bus/bag.h) must hold a run's control, trajectory, weights and
// metrics topics from its first iteration on. The learner is built as the
// live one was: the train options from the run's `run_config` metric (each
// option printed with 17 significant digits, so they read back exactly),
// the scenario, env overrides and seed from the ASSIGN control's run
// config. Each START_ITERATION's groups are assembled from the segments of
// that start and policy version, by runtime::GroupAssembly as the learner
// service does, and appended in worker order; the groups that did not
// deliver every segment are left out, as the live learner leaves out a
// group that broke. After each update the actors' checksums
// (bus::WeightsChecksum of the weights message) are compared with the
// weights the live learner published for that policy version.
//
// With the recorded algorithm the checksums are equal at every iteration
// (the update is deterministic for a seed and the same batches). With
// another algorithm (ReplayOptions::algo) the recorded windows were drawn
// by the recorded policies, not the replaying learner's; the learner takes
// its old log-probabilities from its own actors (not the segments'), so
// its ratios start at 1 as if the data were its own: an off-policy update
// without importance correction. That serves debugging and comparison on
// the same data; checksums are then not compared.
// Thread safety: Replay is a function; call it from one thread.
#ifndef GAMATR_RUNTIME_REPLAY_H_
#define GAMATR_RUNTIME_REPLAY_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr::runtime {

struct ReplayOptions {
  std::string bag;
  // Another algorithm than the recorded one ("" for the recorded one).
  std::string algo;
  // Stop after this many iterations (0: every recorded one).
  int64_t iterations = 0;
  Status Validate() const;
};

struct ReplayIteration {
  int64_t iteration = 0;  // completed iterations after this update
  int64_t version = 0;    // the policy version it made
  int groups = 0;
  // Per agent: the replayed actor's checksum and the recorded one (0 if
  // the bag has no weights of this version for the agent).
  std::vector<uint64_t> replayed, recorded;
  bool verified = false;   // every agent's recorded checksum was there
  bool identical = false;  // ... and equal to the replayed one
  double update_seconds = 0;
};

struct ReplayResult {
  std::string algo, scenario;
  uint64_t seed = 0;
  int64_t iterations = 0;
  int64_t verified = 0, identical = 0;
  int64_t skipped_starts = 0;  // starts with no complete group
  int64_t late_segments = 0;   // segments after their start was replayed
  int64_t stale_segments = 0;  // segments of another policy version
  int64_t bad_segments = 0;    // segments that did not fit their group
  int64_t bad_rows = 0;        // bag rows that could not be read
  // Wall time of the live run's replayed iterations (the first start's
  // receive time to the last replayed version's weights) and of the
  // replay's own loop.
  double live_seconds = 0, replay_seconds = 0;
};

// Replays `options.bag`; `on_iteration` (if set) sees each iteration.
Status Replay(const ReplayOptions& options,
              const std::function<void(const ReplayIteration&)>& on_iteration,
              ReplayResult* result);

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_REPLAY_H_
