// The wire form of one agent's trajectory chunk (msg::TrajectorySegment),
// both directions in one unit: a sim encodes rows of its chunk buffer, the
// learner checks a received segment against its group's batch and decodes
// it into that agent's rows.
// Thread safety: pure functions.
#ifndef GAMATR_RUNTIME_TRAJECTORY_H_
#define GAMATR_RUNTIME_TRAJECTORY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "gamatr.pb.h"
#include "rl/batch.h"

namespace gamatr::runtime {

// The header of a segment.
struct SegmentMeta {
  std::string run;
  uint32_t worker = 0, agent = 0;
  int64_t policy_version = 0, iteration = 0;
  uint32_t episode = 0;
  uint64_t start_id = 0;
  int step_begin = 0;  // row of the iteration's window of the chunk's row 0
  // The window's last chunk: it carries every env's observation after the
  // window. time_limit: that window ends the episode.
  bool final = false;
  bool time_limit = false;
  std::vector<uint32_t> env_ids;  // K
};

// Rows [0, n) of `chunk`, a batch of one agent (M = 1, T >= n), as a
// segment. With meta.final, obs row n of the chunk holds the observations
// after the window.
void EncodeSegment(const SegmentMeta& meta, const rl::RolloutBatch& chunk,
                   int n, msg::TrajectorySegment* out);

// Whether segment `s` fits batch `b` (agent, K, N, D, its rows inside the
// window, and every array of the size its header implies); the error names
// the field.
Status CheckSegment(const msg::TrajectorySegment& s, const rl::RolloutBatch& b);
// Writes a checked segment into agent s.agent()'s rows [step_begin,
// step_begin + num_steps) of `b`, and, if final, its row T of obs.
void DecodeSegment(const msg::TrajectorySegment& s, rl::RolloutBatch* b);

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_TRAJECTORY_H_
