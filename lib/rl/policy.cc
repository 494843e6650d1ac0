#include "rl/policy.h"

#include <algorithm>
#include <cmath>

#include "env/policies.h"
#include "env/rng.h"

namespace gamatr::rl {
namespace {

// Act's working buffers, per thread: acting allocates nothing once they
// (and the caller's ActResult) have grown.
struct ActScratch {
  PolicyHeads heads;
  std::vector<double> pp, pwp, bwp, u;
};

// The heads' probabilities in double, as the sampler's DP wants them: the
// pairing sigmoids (pp) and the option softmaxes (pwp, bwp).
void HeadProbabilities(const PolicyHeads& h, int K, int N, ActScratch* s) {
  s->pp.resize(static_cast<size_t>(K) * N);
  s->pwp.resize(static_cast<size_t>(K) * kNumOptions);
  s->bwp.resize(static_cast<size_t>(K) * kNumOptions);
  for (size_t i = 0; i < s->pp.size(); ++i)
    s->pp[i] = 1.0 / (1.0 + std::exp(-static_cast<double>(h.pair_logits[i])));
  auto softmax = [&](const std::vector<float>& logits, std::vector<double>* p) {
    for (int k = 0; k < K; ++k) {
      const float* l = &logits[static_cast<size_t>(k) * kNumOptions];
      double mx = l[0], sum = 0;
      for (int i = 1; i < kNumOptions; ++i) mx = std::max(mx, double(l[i]));
      double* o = &(*p)[static_cast<size_t>(k) * kNumOptions];
      for (int i = 0; i < kNumOptions; ++i) sum += o[i] = std::exp(l[i] - mx);
      for (int i = 0; i < kNumOptions; ++i) o[i] /= sum;
    }
  };
  softmax(h.power_logits, &s->pwp);
  softmax(h.bw_logits, &s->bwp);
}

// The option drawn by the uniform v from its four probabilities.
int PickOption(const double* probs, double v) {
  double c = 0;
  for (int i = 0; i < kNumOptions - 1; ++i) {
    c += probs[i];
    if (v < c) return i;
  }
  return kNumOptions - 1;
}

int MostLikelyOption(const double* probs) {
  int best = 0;
  for (int i = 1; i < kNumOptions; ++i)
    if (probs[i] > probs[best]) best = i;
  return best;
}

// Row k's action from its counter stream (seed, env, episode, step,
// agent): the velocity by Box-Muller, the pairing, then the two options.
void SampleRow(const ActRequest& r, const float* mu, const float* sd, int k,
               int N, ActScratch* s, ActResult* out) {
  env::Counter c;
  c.env = r.env_ids[k];
  c.episode = r.episodes[k];
  c.step = static_cast<uint32_t>(r.steps[k]);
  c.entity = static_cast<uint32_t>(r.agent);
  c.purpose = env::Purpose::kLearner;
  env::CounterStream rs(r.seed, c);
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
            : static_cast<float>(mu[3 * k + i] + sd[i] * normals[i]);
  }
  std::vector<double>& u = s->u;
  for (int n = 0; n < N; ++n) u[n] = r.deterministic ? 0.5 : rs.Next();
  SamplePairing(s->pp.data() + static_cast<size_t>(k) * N,
                r.allowed + static_cast<size_t>(k) * N, N, r.count_lo[k],
                r.count_hi[k], u.data(),
                out->pairing.data() + static_cast<size_t>(k) * N);
  double up = rs.Next(), ub = rs.Next();
  const double* pw = &s->pwp[4 * k];
  const double* bw = &s->bwp[4 * k];
  out->power[k] = static_cast<int8_t>(r.deterministic ? MostLikelyOption(pw)
                                                      : PickOption(pw, up));
  out->bandwidth[k] = static_cast<int8_t>(r.deterministic ? MostLikelyOption(bw)
                                                          : PickOption(bw, ub));
}

}  // namespace

void Act(const PolicyNet& net, const ActRequest& r, ActResult* out) {
  const int K = r.K, N = net.options().num_gus;
  thread_local ActScratch scratch;
  PolicyHeads& h = scratch.heads;
  net.Forward(r.obs, K, &h);
  float sd[kVelDim];
  for (int i = 0; i < kVelDim; ++i) sd[i] = std::exp(h.log_std[i]);
  HeadProbabilities(h, K, N, &scratch);
  out->vel.assign(static_cast<size_t>(K) * 3, 0.f);
  out->pairing.assign(static_cast<size_t>(K) * N, 0);
  out->power.assign(K, 0);
  out->bandwidth.assign(K, 0);
  scratch.u.resize(N);
  for (int k = 0; k < K; ++k)
    SampleRow(r, h.vel_mean.data(), sd, k, N, &scratch, out);
  // Log-probability of exactly these actions under the distribution the
  // learner evaluates (ComputeLogProbs, rl/heads.h).
  out->logp.resize(K);
  for (int k = 0; k < K; ++k) {
    const size_t row = static_cast<size_t>(k) * N;
    out->logp[k] = JointLogProbRow(
        h, k, N, &out->vel[3 * k], &out->pairing[row], &r.allowed[row],
        r.count_lo[k], r.count_hi[k], out->power[k], out->bandwidth[k]);
  }
}

Status ActInEnvs(const PolicyNet& net, const env::BatchEnv& env,
                 const std::vector<int>& envs, int agent, uint64_t seed,
                 EnvActs* out, bool deterministic) {
  const int n = static_cast<int>(envs.size());
  const int N = env.params().N, D = env.layout().dim;
  out->obs.resize(static_cast<size_t>(n) * D);
  out->allowed.resize(static_cast<size_t>(n) * N);
  out->count_lo.resize(n);
  out->count_hi.resize(n);
  std::vector<int>& steps = out->steps;
  std::vector<uint32_t>&ids = out->env_ids, &eps = out->episodes;
  steps.resize(n);
  ids.resize(n);
  eps.resize(n);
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
  Act(net, req, &out->result);
  return Status::Ok();
}

int TurnGroupCount(int n, int groups, int min_envs) {
  return std::max(1, std::min(groups, n / std::max(1, min_envs)));
}

void TurnGroup(const std::vector<int>& envs, int g, int G,
               std::vector<int>* group) {
  const size_t n = envs.size();
  group->assign(envs.begin() + n * g / G, envs.begin() + n * (g + 1) / G);
}

Status TakeTurn(const PolicyNet& net, env::BatchEnv& env,
                const std::vector<int>& envs, int agent, uint64_t seed,
                const TurnRecord& rec, EnvActs* acts) {
  GAMATR_RETURN_IF_ERROR(
      ActInEnvs(net, env, envs, agent, seed, acts, rec.deterministic));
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
    EnvActionOf(net, env, e, agent, res, i, N,
                &rec.actions[static_cast<size_t>(e) * rec.stride + rec.slot]);
  }
  return Status::Ok();
}

void EnvActionOf(const PolicyNet& net, const env::BatchEnv& env, int e,
                 int agent, const ActResult& res, size_t i, int N,
                 env::AgentAction* act) {
  act->agent = agent;
  const env::Policy* base = net.residual_base();
  env::AgentAction b;
  b.agent = agent;
  // A base that flies the actor's own options gets them first.
  const bool own = base != nullptr && base->FliesGivenOptions();
  if (own) {
    b.power_option = res.power[i] + 1;
    b.bandwidth_option = res.bandwidth[i] + 1;
  }
  const bool add =
      base != nullptr && base->Complete(env, e, agent, &res.pairing[i * N], &b);
  if (!add) {
    for (int j = 0; j < 3; ++j) act->velocity[j] = res.vel[3 * i + j];
    act->power_option = res.power[i] + 1;
    act->bandwidth_option = res.bandwidth[i] + 1;
    return;
  }
  for (int j = 0; j < 3; ++j)
    act->velocity[j] = b.velocity[j] + res.vel[3 * i + j];
  if (own) {
    act->power_option = b.power_option;
    act->bandwidth_option = b.bandwidth_option;
    return;
  }
  act->power_option = (b.power_option - 1 + res.power[i]) % kNumOptions + 1;
  act->bandwidth_option =
      (b.bandwidth_option - 1 + res.bandwidth[i]) % kNumOptions + 1;
}

}  // namespace gamatr::rl
