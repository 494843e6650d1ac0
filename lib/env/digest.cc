#include "env/digest.h"

#include <cstring>
#include <memory>
#include <vector>

#include "env/env.h"
#include "env/policies.h"

namespace gamatr::env {

namespace {

struct Fnv1a {
  uint64_t h = 0xcbf29ce484222325ull;
  void Bytes(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 0x100000001b3ull;
    }
  }
};

}  // namespace

Status RolloutDigest(const DigestOptions& o, RolloutDigests* digest) {
  if (o.steps < 1)
    return Status::InvalidArgument("steps: must be >= 1 (got " +
                                   std::to_string(o.steps) + ")");
  BatchEnv::Options eo;
  eo.params = o.params;
  eo.seed = o.seed;
  eo.num_envs = o.num_envs;
  std::unique_ptr<BatchEnv> env;
  GAMATR_RETURN_IF_ERROR(BatchEnv::Create(eo, &env));
  std::unique_ptr<Policy> policy;
  GAMATR_RETURN_IF_ERROR(MakeBuiltinPolicy("random", &policy));
  const int M = o.params.M, N = o.params.N, K = o.num_envs;
  std::vector<float> obs(env->layout().dim);
  std::vector<uint8_t> allowed(N), pairing(N);
  std::vector<AgentAction> actions(M);
  std::vector<uint32_t> episode(K, 0);
  Fnv1a all, state, seen;
  // Bytes of the dynamics (st) or of an observation (ob), also into `all`.
  auto st = [&](const void* p, size_t n) {
    all.Bytes(p, n);
    state.Bytes(p, n);
  };
  auto ob = [&](const void* p, size_t n) {
    all.Bytes(p, n);
    seen.Bytes(p, n);
  };
  for (int t = 0; t < o.steps; ++t) {
    for (int e = 0; e < K; ++e) {
      for (int k = 0; k < M; ++k) {
        const int agent = env->Order(e)[k];
        PairingMask mask;
        mask.allowed = allowed.data();
        GAMATR_RETURN_IF_ERROR(env->Mask(e, agent, &mask));
        env->Observe(e, agent, obs.data());
        ob(obs.data(), obs.size() * sizeof(float));
        policy->Decide(*env, e, agent, mask, pairing.data(), &actions[k]);
        actions[k].agent = agent;
        GAMATR_RETURN_IF_ERROR(env->SubmitPairing(e, agent, pairing.data()));
      }
      GAMATR_RETURN_IF_ERROR(env->Advance(e, actions.data(), M));
      for (int m = 0; m < M; ++m) {
        const AgentStep& r = env->LastStep(e, m);
        st(&r.reward, sizeof r.reward);
        st(&r.mean_mbps, sizeof r.mean_mbps);
        st(&r.std_mbps, sizeof r.std_mbps);
        st(&r.num_paired, sizeof r.num_paired);
        st(env->UavPos(e, m), 3 * sizeof(double));
      }
      st(env->LastGuRates(e), N * sizeof(double));
      for (int n = 0; n < N; ++n) {
        const auto g = env->GuPos(e, n);
        st(g.data(), sizeof g);
      }
      if (env->Done(e)) env->Reset(e, ++episode[e]);
    }
  }
  digest->all = all.h;
  digest->state = state.h;
  digest->observations = seen.h;
  return Status::Ok();
}

}  // namespace gamatr::env
