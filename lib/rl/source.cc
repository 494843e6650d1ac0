#include "rl/source.h"

#include <algorithm>

#include "rl/policy.h"

namespace gamatr::rl {

RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max) {
  const int r = rollout_steps > 0 ? rollout_steps : T_max;
  const int64_t first = iteration * r;
  RolloutWindow w;
  w.episode = static_cast<uint32_t>(first / T_max);
  w.first_step = static_cast<int>(first % T_max);
  w.steps = r;
  w.episode_length = T_max;
  return w;
}

Status InProcessSource::Create(const env::EnvParams& params, uint64_t seed,
                               int num_envs, uint32_t first_env_id,
                               std::vector<Actor> actors, int rollout_steps,
                               std::unique_ptr<InProcessSource>* out) {
  if (static_cast<int>(actors.size()) != params.M) {
    return Status::InvalidArgument("actors: need one per agent");
  }
  const int r = rollout_steps > 0 ? rollout_steps : params.T_max;
  if (r > params.T_max || params.T_max % r != 0) {
    return Status::InvalidArgument(
        "rollout_steps: must divide T_max (" + std::to_string(params.T_max) +
        "), got " + std::to_string(r));
  }
  env::BatchEnv::Options o;
  o.params = params;
  o.seed = seed;
  o.num_envs = num_envs;
  o.first_env_id = first_env_id;
  std::unique_ptr<env::BatchEnv> env;
  GAMATR_RETURN_IF_ERROR(env::BatchEnv::Create(o, &env));
  out->reset(
      new InProcessSource(std::move(env), std::move(actors), seed, r));
  return Status::Ok();
}

InProcessSource::InProcessSource(std::unique_ptr<env::BatchEnv> env,
                                 std::vector<Actor> actors, uint64_t seed,
                                 int rollout_steps)
    : env_(std::move(env)),
      actors_(std::move(actors)),
      seed_(seed),
      rollout_steps_(rollout_steps) {}

Status InProcessSource::Collect(int64_t iteration, int64_t version,
                                RolloutBatch* b) {
  env::BatchEnv& env = *env_;
  const env::EnvParams& p = env.params();
  const RolloutWindow w = WindowOf(iteration, rollout_steps_, p.T_max);
  const int K = env.num_envs(), M = p.M, N = p.N, D = env.layout().dim,
            T = w.steps;
  b->Resize(T, K, M, N, D);
  b->policy_version = version;
  b->episode_length = p.T_max;
  for (int e = 0; e < K; ++e) {
    const bool continues = primed_ && env.episode(e) == w.episode &&
                           env.step(e) == w.first_step;
    if (w.first_step == 0)
      env.Reset(e, w.episode);
    else if (!continues)
      GAMATR_RETURN_IF_ERROR(env.ResetAt(e, w.episode, w.first_step));
  }
  primed_ = true;

  std::vector<int> envs;  // envs where the acting agent is at this position
  std::vector<env::AgentAction> actions(static_cast<size_t>(K) * M);
  EnvActs acts;
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < M; ++k) {
      for (int a = 0; a < M; ++a) {
        envs.clear();
        for (int e = 0; e < K; ++e)
          if (env.Order(e)[k] == a) envs.push_back(e);
        if (envs.empty()) continue;
        GAMATR_RETURN_IF_ERROR(
            ActInEnvs(actors_[a], env, envs, a, seed_, &acts));
        const int n = static_cast<int>(envs.size());
        const std::vector<float>& obs = acts.obs;
        const std::vector<uint8_t>& allowed = acts.allowed;
        const std::vector<int>& lo = acts.count_lo;
        const std::vector<int>& hi = acts.count_hi;
        const ActResult& res = acts.result;
        for (int i = 0; i < n; ++i) {
          const int e = envs[i];
          const size_t s = b->StepIndex(t, e, a);
          std::copy_n(&obs[static_cast<size_t>(i) * D], D, &b->obs[s * D]);
          std::copy_n(&allowed[static_cast<size_t>(i) * N], N,
                      &b->allowed[s * N]);
          std::copy_n(&res.pairing[static_cast<size_t>(i) * N], N,
                      &b->pairing[s * N]);
          std::copy_n(&res.vel[3 * i], 3, &b->vel[s * 3]);
          b->count_lo[s] = static_cast<int16_t>(lo[i]);
          b->count_hi[s] = static_cast<int16_t>(hi[i]);
          b->power[s] = res.power[i];
          b->bandwidth[s] = res.bandwidth[i];
          b->logp[s] = res.logp[i];
          GAMATR_RETURN_IF_ERROR(env.SubmitPairing(
              e, a, &res.pairing[static_cast<size_t>(i) * N]));
          env::AgentAction& act = actions[static_cast<size_t>(e) * M + a];
          act.agent = a;
          for (int j = 0; j < 3; ++j) act.velocity[j] = res.vel[3 * i + j];
          act.power_option = res.power[i] + 1;
          act.bandwidth_option = res.bandwidth[i] + 1;
        }
      }
    }
    for (int e = 0; e < K; ++e) {
      GAMATR_RETURN_IF_ERROR(
          env.Advance(e, &actions[static_cast<size_t>(e) * M], M));
      for (int m = 0; m < M; ++m) {
        const size_t s = b->StepIndex(t, e, m);
        b->reward[s] = static_cast<float>(env.LastStep(e, m).reward);
        b->mean_rate[s] = static_cast<float>(env.LastStep(e, m).mean_mbps);
        b->std_rate[s] = static_cast<float>(env.LastStep(e, m).std_mbps);
      }
    }
  }
  if (p.system_reward()) ApplySystemReward(p.lambda, b);
  // Final observations, for bootstrapping at the cut.
  for (int e = 0; e < K; ++e) {
    for (int m = 0; m < M; ++m) {
      env.Observe(e, m, &b->obs[b->StepIndex(T, e, m) * D]);
    }
  }
  return Status::Ok();
}

}  // namespace gamatr::rl
