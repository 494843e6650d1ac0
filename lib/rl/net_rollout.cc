#include "rl/net_rollout.h"

#include <algorithm>

#include "rl/rollout.h"

namespace gamatr::rl {

RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max) {
  return WindowOf(iteration, rollout_steps, T_max, 0);
}

int64_t StaggerOffset(int e, int K, int rollout_steps, int T_max) {
  const int r = RolloutSteps(rollout_steps, T_max);
  const int64_t windows = T_max / r;  // per episode
  return r * (static_cast<int64_t>(e) * windows / std::max(K, 1));
}

RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max,
                       int64_t offset) {
  const int r = RolloutSteps(rollout_steps, T_max);
  const int64_t first = iteration * r + offset;
  RolloutWindow w;
  w.episode = static_cast<uint32_t>(first / T_max);
  w.first_step = static_cast<int>(first % T_max);
  w.steps = r;
  w.episode_length = T_max;
  return w;
}

Status NetRollout::Create(const Options& o, std::unique_ptr<NetRollout>* out) {
  const env::EnvParams& params = o.params;
  if (!o.builtin.empty() && static_cast<int>(o.builtin.size()) != params.M) {
    return Status::InvalidArgument("builtin: need one entry per agent");
  }
  GAMATR_RETURN_IF_ERROR(CheckRolloutSteps(o.rollout_steps, params.T_max));
  const int r = RolloutSteps(o.rollout_steps, params.T_max);
  env::BatchEnv::Options eo;
  eo.params = params;
  eo.seed = o.seed;
  eo.num_envs = o.num_envs;
  eo.first_env_id = o.first_env_id;
  std::unique_ptr<env::BatchEnv> env;
  GAMATR_RETURN_IF_ERROR(env::BatchEnv::Create(eo, &env));
  Options kept = o;
  kept.rollout_steps = r;
  out->reset(new NetRollout(kept, std::move(env)));
  return Status::Ok();
}

NetRollout::NetRollout(const Options& o, std::unique_ptr<env::BatchEnv> env)
    : opt_(o), env_(std::move(env)) {}

RolloutWindow NetRollout::Window(int64_t iteration, int e) const {
  const int T_max = env_->params().T_max;
  const int64_t offset = opt_.stagger ? StaggerOffset(e, env_->num_envs(),
                                                      opt_.rollout_steps, T_max)
                                      : 0;
  return WindowOf(iteration, opt_.rollout_steps, T_max, offset);
}

Status NetRollout::ActBuiltin(int a, const std::vector<int>& envs, int t,
                              RolloutBatch* b,
                              std::vector<env::AgentAction>* actions) {
  env::BatchEnv& env = *env_;
  const int M = b->M, N = b->N, D = b->D;
  std::vector<uint8_t> allowed(N), pairing(N);
  for (int e : envs) {
    const size_t s = b->StepIndex(t, e, a);
    env::PairingMask mask;
    mask.allowed = allowed.data();
    GAMATR_RETURN_IF_ERROR(env.Mask(e, a, &mask));
    env.Observe(e, a, &b->obs[s * D]);
    env::AgentAction& act = (*actions)[static_cast<size_t>(e) * M + a];
    act = env::AgentAction{};
    act.agent = a;
    opt_.builtin[a]->Decide(env, e, a, mask, pairing.data(), &act);
    std::copy_n(allowed.data(), N, &b->allowed[s * N]);
    std::copy_n(pairing.data(), N, &b->pairing[s * N]);
    for (int j = 0; j < 3; ++j)
      b->vel[s * 3 + j] = static_cast<float>(act.velocity[j]);
    b->count_lo[s] = static_cast<int16_t>(mask.min_count);
    b->count_hi[s] = static_cast<int16_t>(mask.max_count);
    b->power[s] = static_cast<int8_t>(act.power_option - 1);
    b->bandwidth[s] = static_cast<int8_t>(act.bandwidth_option - 1);
    b->logp[s] = 0.0f;
    GAMATR_RETURN_IF_ERROR(env.SubmitPairing(e, a, pairing.data()));
  }
  return Status::Ok();
}

void NetRollout::RecordTrace(int step) {
  const env::BatchEnv& env = *env_;
  const int M = env.params().M, N = env.params().N;
  TraceStep ts;
  ts.step = step;
  for (int m = 0; m < M; ++m)
    ts.uav_pos.insert(ts.uav_pos.end(), env.UavPos(0, m), env.UavPos(0, m) + 3);
  ts.gu_uav.assign(N, -1);
  for (int n = 0; n < N; ++n) {
    const auto g = env.GuPos(0, n);
    ts.gu_pos.insert(ts.gu_pos.end(), g.begin(), g.end());
    for (int m = 0; m < M; ++m)
      if (env.LastPairing(0, m)[n]) ts.gu_uav[n] = m;
  }
  opt_.trace->push_back(std::move(ts));
}

Status NetRollout::Collect(int64_t iteration, int64_t version,
                           const std::vector<PolicyNet>& nets,
                           RolloutBatch* b) {
  if (static_cast<int>(nets.size()) != env_->params().M)
    return Status::InvalidArgument("nets: need one per agent");
  env::BatchEnv& env = *env_;
  const env::EnvParams& p = env.params();
  const RolloutWindow w = WindowOf(iteration, opt_.rollout_steps, p.T_max);
  const int K = env.num_envs(), M = p.M, N = p.N, D = env.layout().dim,
            T = w.steps;
  b->Resize(T, K, M, N, D);
  b->policy_version = version;
  b->episode_length = p.T_max;
  for (int e = 0; e < K; ++e) {
    const RolloutWindow we = Window(iteration, e);
    const bool continues =
        primed_ && env.episode(e) == we.episode && env.step(e) == we.first_step;
    if (we.first_step == 0)
      env.Reset(e, we.episode);
    else if (!continues)
      GAMATR_RETURN_IF_ERROR(env.ResetAt(e, we.episode, we.first_step));
  }
  primed_ = true;

  std::vector<int> envs;   // envs where the acting agent is at this position
  std::vector<int> group;  // one group of them (TurnGroupCount)
  std::vector<env::AgentAction> actions(static_cast<size_t>(K) * M);
  EnvActs acts;
  for (int t = 0; t < T; ++t) {
    for (int k = 0; k < M; ++k) {
      for (int a = 0; a < M; ++a) {
        envs.clear();
        for (int e = 0; e < K; ++e)
          if (env.Order(e)[k] == a) envs.push_back(e);
        if (envs.empty()) continue;
        if (!opt_.builtin.empty() && opt_.builtin[a]) {
          GAMATR_RETURN_IF_ERROR(ActBuiltin(a, envs, t, b, &actions));
          continue;
        }
        TurnRecord rec;
        rec.batch = b;
        rec.t = t;
        rec.slot = a;
        rec.actions = actions.data();
        rec.stride = M;
        rec.deterministic = opt_.deterministic;
        const int n = static_cast<int>(envs.size());
        const int G = TurnGroupCount(n, opt_.turn_groups, opt_.turn_group_min);
        for (int g = 0; g < G; ++g) {
          TurnGroup(envs, g, G, &group);
          GAMATR_RETURN_IF_ERROR(
              TakeTurn(nets[a], env, group, a, opt_.seed, rec, &acts));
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
    if (opt_.trace) RecordTrace(w.first_step + t);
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
