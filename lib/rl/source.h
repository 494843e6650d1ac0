// Rollout sources: where a learner's on-policy batches come from. The
// learner service implements one over DDS; InProcessSource steps the
// environment library in this process with the learner's own actors.
// Thread safety: not thread-safe.
#ifndef GAMATR_RL_SOURCE_H_
#define GAMATR_RL_SOURCE_H_

#include <memory>
#include <vector>

#include "common/status.h"
#include "env/env.h"
#include "env/policies.h"
#include "rl/actor.h"
#include "rl/batch.h"
#include "rl/policy.h"

namespace gamatr::rl {

// The part of the episode schedule that one iteration collects when every
// env steps `rollout_steps` (a divisor of T_max) per iteration: steps
// [first_step, first_step + steps) of episode number `episode`.
struct RolloutWindow {
  uint32_t episode = 0;
  int first_step = 0;
  int steps = 0;
  int episode_length = 0;  // T_max
  bool ends_episode() const { return first_step + steps == episode_length; }
};
RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max);

// Env 0 after one step: where everyone is and who serves whom.
struct TraceStep {
  int step = 0;                 // the step's index in its episode
  std::vector<double> uav_pos;  // M x 3 (x, y, z), after the move
  std::vector<double> gu_pos;   // N x 2 (x, y), after the move
  std::vector<int> gu_uav;      // N: the UAV (0-based) paired at the step
};

class RolloutSource {
 public:
  virtual ~RolloutSource() = default;
  // The batch of iteration `iteration`, collected with policy `version`:
  // the window WindowOf(iteration, ...) in every env it drives.
  virtual Status Collect(int64_t iteration, int64_t version,
                         RolloutBatch* out) = 0;
};

// Steps K envs (env ids first_env_id ..) with the given actors (shared
// modules, so the learner's updates are seen). Every agent of a step acts
// in the pairing order; one actor call covers all envs where that agent is
// at that position. An agent may instead play a built-in policy (a frozen
// opponent of a best-response run); its rows of the batch then hold its
// actions with log-probability 0. Envs keep their state from one window to
// the next; an env that is not where the window begins (the first call of a
// resumed run) starts the window on a fresh world (BatchEnv::ResetAt).
class InProcessSource : public RolloutSource {
 public:
  struct Options {
    env::EnvParams params;
    uint64_t seed = 0;          // the run's seed (world and action draws)
    int num_envs = 1;           // K
    uint32_t first_env_id = 0;  // env ids first_env_id .. + K - 1
    int rollout_steps = 0;      // steps per window; 0: T_max; divides T_max
    // A turn's envs in groups (rl/policy.h: TurnGroupCount).
    int turn_groups = kDefaultTurnGroups;
    int turn_group_min = kDefaultTurnGroupMin;
    // Per agent: a built-in policy it plays instead of its actor, or null.
    // Empty: every agent plays its actor. Not owned; must outlive the source.
    std::vector<const env::Policy*> builtin;
    // If set, every step of env 0 is appended here. Not owned.
    std::vector<TraceStep>* trace = nullptr;
    // Actors play the modes of their distributions (evaluation) instead of
    // samples.
    bool deterministic = false;
  };
  static Status Create(const Options& options, std::vector<Actor> actors,
                       std::unique_ptr<InProcessSource>* out);
  Status Collect(int64_t iteration, int64_t version,
                 RolloutBatch* out) override;

 private:
  InProcessSource(const Options& o, std::unique_ptr<env::BatchEnv> env,
                  std::vector<Actor> actors);
  // Agent a at this position in `envs` plays its built-in policy.
  Status ActBuiltin(int a, const std::vector<int>& envs, int t, RolloutBatch* b,
                    std::vector<env::AgentAction>* actions);
  // Appends env 0's state after step `step` to opt_.trace.
  void RecordTrace(int step);

  Options opt_;
  std::unique_ptr<env::BatchEnv> env_;
  std::vector<Actor> actors_;
  std::vector<PolicyNet> nets_;  // acting copies, refreshed per Collect
  bool primed_ = false;          // envs hold a world of this source's schedule
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_SOURCE_H_
