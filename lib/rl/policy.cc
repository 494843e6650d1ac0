#include "rl/policy.h"

#include <algorithm>
#include <cmath>

#include "env/rng.h"

namespace gamatr::rl {

void Act(Actor& actor, const ActRequest& r, ActResult* out) {
  torch::NoGradGuard no_grad;
  const int K = r.K, N = actor->options().num_gus, D = actor->options().obs_dim;
  torch::Tensor obs =
      torch::from_blob(const_cast<float*>(r.obs), {K, D}, torch::kFloat32);
  HeadOutputs h = actor->forward(obs);
  torch::Tensor mean = h.vel_mean.contiguous();
  torch::Tensor std = h.vel_log_std.exp().contiguous();
  torch::Tensor p =
      torch::sigmoid(h.pair_logits.to(torch::kFloat64)).contiguous();
  torch::Tensor pw =
      torch::softmax(h.power_logits.to(torch::kFloat64), 1).contiguous();
  torch::Tensor bw =
      torch::softmax(h.bw_logits.to(torch::kFloat64), 1).contiguous();
  const float* mu = mean.data_ptr<float>();
  const float* sd = std.data_ptr<float>();
  const double* pp = p.data_ptr<double>();
  const double* pwp = pw.data_ptr<double>();
  const double* bwp = bw.data_ptr<double>();
  out->vel.assign(static_cast<size_t>(K) * 3, 0.f);
  out->pairing.assign(static_cast<size_t>(K) * N, 0);
  out->power.assign(K, 0);
  out->bandwidth.assign(K, 0);
  std::vector<double> u(N);
  auto pick = [](const double* probs, double v) {
    double c = 0;
    for (int i = 0; i < kNumOptions - 1; ++i) {
      c += probs[i];
      if (v < c) return i;
    }
    return kNumOptions - 1;
  };
  auto argmax = [](const double* probs) {
    int best = 0;
    for (int i = 1; i < kNumOptions; ++i)
      if (probs[i] > probs[best]) best = i;
    return best;
  };
  for (int k = 0; k < K; ++k) {
    env::Counter c;
    c.env = r.env_ids[k];
    c.episode = r.episodes[k];
    c.step = static_cast<uint32_t>(r.steps[k]);
    c.entity = static_cast<uint32_t>(r.agent);
    c.purpose = env::Purpose::kLearner;
    env::CounterStream rs(r.seed, c);
    // Gaussian velocity by Box-Muller (two normals per pair of uniforms).
    double normals[4];
    for (int i = 0; i < 4; i += 2) {
      double u1 = rs.Next(), u2 = rs.Next();
      double rad = std::sqrt(-2.0 * std::log(u1));
      normals[i] = rad * std::cos(6.28318530717958647692 * u2);
      normals[i + 1] = rad * std::sin(6.28318530717958647692 * u2);
    }
    for (int i = 0; i < 3; ++i) {
      out->vel[3 * k + i] =
          r.deterministic
              ? mu[3 * k + i]
              : static_cast<float>(mu[3 * k + i] + sd[3 * k + i] * normals[i]);
    }
    for (int n = 0; n < N; ++n) u[n] = r.deterministic ? 0.5 : rs.Next();
    SamplePairing(pp + static_cast<size_t>(k) * N,
                  r.allowed + static_cast<size_t>(k) * N, N, r.count_lo[k],
                  r.count_hi[k], u.data(),
                  out->pairing.data() + static_cast<size_t>(k) * N);
    double up = rs.Next(), ub = rs.Next();
    out->power[k] = static_cast<int8_t>(
        r.deterministic ? argmax(pwp + 4 * k) : pick(pwp + 4 * k, up));
    out->bandwidth[k] = static_cast<int8_t>(
        r.deterministic ? argmax(bwp + 4 * k) : pick(bwp + 4 * k, ub));
  }
  // Log-probability of exactly these actions under the same distribution
  // the learner evaluates.
  ActionBatch a;
  a.vel = torch::from_blob(out->vel.data(), {K, 3}, torch::kFloat32);
  a.pairing = torch::from_blob(out->pairing.data(), {K, N}, torch::kUInt8)
                  .to(torch::kFloat32);
  a.allowed =
      torch::from_blob(const_cast<uint8_t*>(r.allowed), {K, N}, torch::kUInt8)
          .to(torch::kBool);
  a.count_lo =
      torch::from_blob(const_cast<int*>(r.count_lo), {K}, torch::kInt32)
          .to(torch::kLong);
  a.count_hi =
      torch::from_blob(const_cast<int*>(r.count_hi), {K}, torch::kInt32)
          .to(torch::kLong);
  a.power =
      torch::from_blob(out->power.data(), {K}, torch::kInt8).to(torch::kLong);
  a.bandwidth = torch::from_blob(out->bandwidth.data(), {K}, torch::kInt8)
                    .to(torch::kLong);
  torch::Tensor lp = ComputeLogProbs(h, a).total.contiguous();
  out->logp.assign(lp.data_ptr<float>(), lp.data_ptr<float>() + K);
}

Status ActInEnvs(Actor& actor, const env::BatchEnv& env,
                 const std::vector<int>& envs, int agent, uint64_t seed,
                 EnvActs* out, bool deterministic) {
  const int n = static_cast<int>(envs.size());
  const int N = env.params().N, D = env.layout().dim;
  out->obs.resize(static_cast<size_t>(n) * D);
  out->allowed.resize(static_cast<size_t>(n) * N);
  out->count_lo.resize(n);
  out->count_hi.resize(n);
  std::vector<int> steps(n);
  std::vector<uint32_t> ids(n), eps(n);
  for (int i = 0; i < n; ++i) {
    const int e = envs[i];
    env::PairingMask mask;
    mask.allowed = &out->allowed[static_cast<size_t>(i) * N];
    GAMATR_RETURN_IF_ERROR(env.Mask(e, agent, &mask));
    out->count_lo[i] = mask.min_count;
    out->count_hi[i] = mask.max_count;
    env.Observe(e, agent, &out->obs[static_cast<size_t>(i) * D]);
    ids[i] = env.env_id(e);
    eps[i] = env.episode(e);
    steps[i] = env.step(e);
  }
  ActRequest req;
  req.K = n;
  req.agent = agent;
  req.seed = seed;
  req.obs = out->obs.data();
  req.allowed = out->allowed.data();
  req.count_lo = out->count_lo.data();
  req.count_hi = out->count_hi.data();
  req.env_ids = ids.data();
  req.episodes = eps.data();
  req.steps = steps.data();
  req.deterministic = deterministic;
  Act(actor, req, &out->result);
  return Status::Ok();
}

Status TakeTurn(Actor& actor, env::BatchEnv& env, const std::vector<int>& envs,
                int agent, uint64_t seed, const TurnRecord& rec,
                EnvActs* acts) {
  GAMATR_RETURN_IF_ERROR(
      ActInEnvs(actor, env, envs, agent, seed, acts, rec.deterministic));
  RolloutBatch& b = *rec.batch;
  const int N = b.N, D = b.D;
  const ActResult& res = acts->result;
  for (size_t i = 0; i < envs.size(); ++i) {
    const int e = envs[i];
    const size_t s = b.StepIndex(rec.t, e, rec.slot);
    const uint8_t* pairing = &res.pairing[i * N];
    std::copy_n(&acts->obs[i * D], D, &b.obs[s * D]);
    std::copy_n(&acts->allowed[i * N], N, &b.allowed[s * N]);
    std::copy_n(pairing, N, &b.pairing[s * N]);
    std::copy_n(&res.vel[3 * i], 3, &b.vel[s * 3]);
    b.count_lo[s] = static_cast<int16_t>(acts->count_lo[i]);
    b.count_hi[s] = static_cast<int16_t>(acts->count_hi[i]);
    b.power[s] = res.power[i];
    b.bandwidth[s] = res.bandwidth[i];
    b.logp[s] = res.logp[i];
    GAMATR_RETURN_IF_ERROR(env.SubmitPairing(e, agent, pairing));
    env::AgentAction& act =
        rec.actions[static_cast<size_t>(e) * rec.stride + rec.slot];
    act.agent = agent;
    for (int j = 0; j < 3; ++j) act.velocity[j] = res.vel[3 * i + j];
    act.power_option = res.power[i] + 1;
    act.bandwidth_option = res.bandwidth[i] + 1;
  }
  return Status::Ok();
}

}  // namespace gamatr::rl
