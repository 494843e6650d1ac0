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
  template <typename T>
  void Value(T v) {
    Bytes(&v, sizeof v);
  }
};

}  // namespace

Status RolloutDigest(const DigestOptions& o, uint64_t* digest) {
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
  Fnv1a f;
  for (int t = 0; t < o.steps; ++t) {
    for (int e = 0; e < K; ++e) {
      for (int k = 0; k < M; ++k) {
        const int agent = env->Order(e)[k];
        PairingMask mask;
        mask.allowed = allowed.data();
        GAMATR_RETURN_IF_ERROR(env->Mask(e, agent, &mask));
        env->Observe(e, agent, obs.data());
        f.Bytes(obs.data(), obs.size() * sizeof(float));
        policy->Decide(*env, e, agent, mask, pairing.data(), &actions[k]);
        actions[k].agent = agent;
        GAMATR_RETURN_IF_ERROR(env->SubmitPairing(e, agent, pairing.data()));
      }
      GAMATR_RETURN_IF_ERROR(env->Advance(e, actions.data(), M));
      for (int m = 0; m < M; ++m) {
        const AgentStep& r = env->LastStep(e, m);
        f.Value(r.reward);
        f.Value(r.mean_mbps);
        f.Value(r.std_mbps);
        f.Value(r.num_paired);
        f.Bytes(env->UavPos(e, m), 3 * sizeof(double));
      }
      f.Bytes(env->LastGuRates(e), N * sizeof(double));
      for (int n = 0; n < N; ++n) {
        const auto g = env->GuPos(e, n);
        f.Bytes(g.data(), sizeof g);
      }
      if (env->Done(e)) env->Reset(e, ++episode[e]);
    }
  }
  *digest = f.h;
  return Status::Ok();
}

}  // namespace gamatr::env
