#include "rl/imitation.h"

#include <memory>
#include <vector>

#include "env/policies.h"
#include "rl/source.h"

namespace gamatr::rl {

Status Imitate(const env::EnvParams& params, uint64_t seed, Learner* learner,
               const ImitationProgress& progress) {
  const TrainOptions& o = learner->options();
  if (o.imitate.empty())
    return Status::InvalidArgument("imitate: no policy to imitate");
  std::unique_ptr<env::Policy> policy;
  GAMATR_RETURN_IF_ERROR(env::MakeBuiltinPolicy(o.imitate, &policy));
  InProcessSource::Options so;
  so.params = params;
  so.seed = seed;
  so.num_envs = o.envs;
  so.first_env_id = kImitationEnvBase;
  so.rollout_steps = o.rollout_steps;
  so.builtin.assign(params.M, policy.get());
  std::unique_ptr<InProcessSource> source;
  GAMATR_RETURN_IF_ERROR(
      InProcessSource::Create(so, learner->actors(), &source));
  for (int i = 0; i < o.imitate_iterations; ++i) {
    RolloutBatch batch;
    GAMATR_RETURN_IF_ERROR(source->Collect(i, learner->version(), &batch));
    ImitationStats st;
    GAMATR_RETURN_IF_ERROR(
        learner->Imitate(batch, o.imitate_epochs, o.imitate_lr, &st));
    if (progress) progress(i, st);
  }
  return Status::Ok();
}

}  // namespace gamatr::rl
