// Imitation before the first iteration (train.imitate): the learner's
// actors fitted to a built-in policy's play, and its critic to that
// play's returns, so training starts from the built-in policy instead of
// the actors' initialisation. The play is collected in this process on
// worlds of their own (env ids from kImitationEnvBase), windows of the
// run's shape (train.envs x train.rollout_steps), every agent playing the
// built-in policy; Learner::Imitate fits each window.
// Thread safety: not thread-safe (it drives one learner).
#ifndef GAMATR_RL_IMITATION_H_
#define GAMATR_RL_IMITATION_H_

#include <cstdint>
#include <functional>

#include "common/status.h"
#include "env/params.h"
#include "rl/learner.h"

namespace gamatr::rl {

// The first env id of the imitation worlds: far above any training env
// id, so no training world is an imitation world.
constexpr uint32_t kImitationEnvBase = 1u << 30;

// Called after each imitation window (0-based) with what it measured.
using ImitationProgress = std::function<void(int, const ImitationStats&)>;

// Runs the learner's train.imitate_iterations windows of imitation of
// train.imitate (which must be set) on worlds of the run's seed `seed`.
// The learner's iteration is left as it is.
Status Imitate(const env::EnvParams& params, uint64_t seed, Learner* learner,
               const ImitationProgress& progress = {});

}  // namespace gamatr::rl

#endif  // GAMATR_RL_IMITATION_H_
