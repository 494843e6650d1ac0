// The rollout length of an iteration: one definition for the learner, the
// in-process source and the experiment grid (header-only, no LibTorch).
// Thread safety: pure functions.
#ifndef GAMATR_RL_ROLLOUT_H_
#define GAMATR_RL_ROLLOUT_H_

#include <algorithm>
#include <string>

#include "common/status.h"

namespace gamatr::rl {

// train.rollout_steps when not set: 100 steps of every env per iteration
// (the sweep in docs/benchmarks.md). 0 means whole episodes.
constexpr int kDefaultRolloutSteps = 100;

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
