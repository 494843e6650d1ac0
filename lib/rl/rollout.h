// The rollout length of an iteration: one definition for the learner, the
// in-process source and the experiment grid (header-only, no LibTorch).
// Thread safety: pure functions.
#ifndef GAMATR_RL_ROLLOUT_H_
#define GAMATR_RL_ROLLOUT_H_

#include <algorithm>
#include <cstdint>
#include <string>

#include "common/status.h"

namespace gamatr::rl {

// An iteration's rollout when not set: train.envs = 40 envs stepped
// together, train.rollout_steps = 10 steps of each (0 means whole
// episodes). The same 400 samples per agent and update as 4 x 100, drawn
// from 40 episodes at once, with one policy forward for 40 envs: every
// learner ends higher on paper-2x8 in less process time (docs/benchmarks.md,
// "The grid's defaults"). The trainer, the learner service and the grid
// read these.
constexpr int kDefaultEnvs = 40;
constexpr int kDefaultRolloutSteps = 10;

// The evaluation episodes' seed (gamatr-train --evaluate, the best
// responses, the grid's evaluation report): far from the training seeds
// (1, 2, ...), so no evaluation world is a training world. Env e of E
// evaluation episodes is env e of a batch of E envs of this seed, as
// `gamatr-env rollout --seed kEvalSeed --episodes E --envs E` steps it.
constexpr uint64_t kEvalSeed = 1000003;

// The steps per iteration for episodes of T_max steps: rollout_steps capped
// at T_max (0: T_max).
inline int RolloutSteps(int rollout_steps, int T_max) {
  return rollout_steps > 0 ? std::min(rollout_steps, T_max) : T_max;
}

// OK if the rollout length divides T_max; the message names
// train.rollout_steps' key.
inline Status CheckRolloutSteps(int rollout_steps, int T_max) {
  if (rollout_steps < 0)
    return Status::InvalidArgument("rollout_steps: must be >= 0 (0: T_max)");
  const int r = RolloutSteps(rollout_steps, T_max);
  if (r < 1 || T_max % r != 0) {
    return Status::InvalidArgument("rollout_steps: must divide T_max (" +
                                   std::to_string(T_max) + "), got " +
                                   std::to_string(r));
  }
  return Status::Ok();
}

}  // namespace gamatr::rl

#endif  // GAMATR_RL_ROLLOUT_H_
