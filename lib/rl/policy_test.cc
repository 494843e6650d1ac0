#include "rl/policy.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "env/policies.h"

namespace gamatr::rl {
namespace {

// A net whose every weight is zero: its heads are their biases, so the
// tests below set its velocity mean and option logits directly.
PolicyNet BiasOnlyNet(const env::BatchEnv& env, const std::string& residual,
                      float vel_bias, int power_mode, int bw_mode) {
  PolicyNetOptions o;
  o.obs_dim = env.layout().dim;
  o.num_gus = env.params().N;
  o.hidden = {4};
  o.residual = residual;
  EXPECT_TRUE(o.Validate().ok()) << o.Validate().ToString();
  PolicyNet net(o);
  const std::vector<float> vel(kVelDim, vel_bias);
  std::vector<float> power(kNumOptions, 0.f), bw(kNumOptions, 0.f);
  power[power_mode] = 5.f;
  bw[bw_mode] = 5.f;
  EXPECT_TRUE(net.Set("vel.bias", {kVelDim}, vel.data()).ok());
  EXPECT_TRUE(net.Set("power.bias", {kNumOptions}, power.data()).ok());
  EXPECT_TRUE(net.Set("bw.bias", {kNumOptions}, bw.data()).ok());
  return net;
}

// With a residual base, the env action is the base's action for the drawn
// pairing plus the net's velocity, and option k counts from the base's;
// without one, the net's own. Over a whole episode of paper-2x8, every
// agent, so both the one-GU first mover and the last mover are covered.
TEST(PolicyTest, EnvActionAddsTheNetToTheResidualBase) {
  env::EnvParams p;
  ASSERT_TRUE(env::MakeParams("paper-2x8", {{"T_max", "20"}}, &p).ok());
  env::BatchEnv::Options eo;
  eo.params = p;
  eo.seed = 3;
  eo.num_envs = 2;
  std::unique_ptr<env::BatchEnv> env;
  ASSERT_TRUE(env::BatchEnv::Create(eo, &env).ok());
  for (int e = 0; e < 2; ++e) env->Reset(e, 0);
  std::unique_ptr<env::Policy> base;
  ASSERT_TRUE(env::MakeResidualBase("greedy-search", &base).ok());
  const PolicyNet plain = BiasOnlyNet(*env, "", 0.25f, 2, 3);
  const PolicyNet zero = BiasOnlyNet(*env, "greedy-search", 0.f, 0, 0);
  const PolicyNet shifted = BiasOnlyNet(*env, "greedy-search", 0.25f, 1, 3);
  ASSERT_NE(zero.residual_base(), nullptr);
  EXPECT_EQ(plain.residual_base(), nullptr);
  int distance_steps = 0;
  for (int t = 0; t < p.T_max; ++t) {
    std::vector<env::AgentAction> acts(2 * p.M);
    for (int k = 0; k < p.M; ++k) {
      for (int e = 0; e < 2; ++e) {
        const int a = env->Order(e)[k];
        // The three nets' pairing logits are all 0: the same pairing.
        EnvActs turn, turn_sh, turn_own;
        ASSERT_TRUE(ActInEnvs(zero, *env, {e}, a, 7, &turn, true).ok());
        ASSERT_TRUE(ActInEnvs(shifted, *env, {e}, a, 7, &turn_sh, true).ok());
        ASSERT_TRUE(ActInEnvs(plain, *env, {e}, a, 7, &turn_own, true).ok());
        ASSERT_EQ(turn_sh.result.pairing, turn.result.pairing);
        ASSERT_EQ(turn_own.result.pairing, turn.result.pairing);
        env::AgentAction want, got, sh, own;
        want.agent = a;
        ASSERT_TRUE(
            base->Complete(*env, e, a, turn.result.pairing.data(), &want));
        EnvActionOf(zero, *env, e, a, turn.result, 0, p.N, &got);
        EnvActionOf(shifted, *env, e, a, turn_sh.result, 0, p.N, &sh);
        EnvActionOf(plain, *env, e, a, turn_own.result, 0, p.N, &own);
        for (int j = 0; j < 3; ++j) {
          EXPECT_DOUBLE_EQ(got.velocity[j], want.velocity[j]);
          EXPECT_DOUBLE_EQ(sh.velocity[j], want.velocity[j] + 0.25);
          EXPECT_DOUBLE_EQ(own.velocity[j], 0.25);
        }
        EXPECT_EQ(got.power_option, want.power_option);
        EXPECT_EQ(got.bandwidth_option, want.bandwidth_option);
        EXPECT_EQ(sh.power_option, want.power_option % 4 + 1);
        EXPECT_EQ(sh.bandwidth_option, (want.bandwidth_option + 2) % 4 + 1);
        EXPECT_EQ(own.power_option, 3);
        EXPECT_EQ(own.bandwidth_option, 4);
        distance_steps +=
            want.power_option == static_cast<int>(env::AllocOption::kDistance);
        ASSERT_TRUE(env->SubmitPairing(e, a, turn.result.pairing.data()).ok());
        acts[e * p.M + a] = got;
      }
    }
    for (int e = 0; e < 2; ++e)
      ASSERT_TRUE(env->Advance(e, &acts[e * p.M], p.M).ok());
  }
  // The base's options vary, so the count from them is exercised.
  EXPECT_GT(distance_steps, 0);
  EXPECT_LT(distance_steps, 2 * p.M * p.T_max);
}

// With greedy-search:own the net's options are played as drawn and the
// base flies them: the velocity is greedy-search:POWER,BANDWIDTH's for
// those options plus the net's.
TEST(PolicyTest, AnOwnOptionsBaseFliesTheNetsOptions) {
  env::EnvParams p;
  ASSERT_TRUE(env::MakeParams("paper-2x8", {{"T_max", "20"}}, &p).ok());
  env::BatchEnv::Options eo;
  eo.params = p;
  eo.seed = 5;
  std::unique_ptr<env::BatchEnv> env;
  ASSERT_TRUE(env::BatchEnv::Create(eo, &env).ok());
  env->Reset(0, 0);
  std::unique_ptr<env::Policy> fixed;
  ASSERT_TRUE(
      env::MakeBuiltinPolicy("greedy-search:distance,even", &fixed).ok());
  // Net option 2 is distance (3), option 1 even (2).
  const PolicyNet net = BiasOnlyNet(*env, "greedy-search:own", -0.125f, 2, 1);
  for (int k = 0; k < p.M; ++k) {
    const int a = env->Order(0)[k];
    EnvActs turn;
    ASSERT_TRUE(ActInEnvs(net, *env, {0}, a, 7, &turn, true).ok());
    env::AgentAction want, got;
    want.agent = a;
    ASSERT_TRUE(fixed->Complete(*env, 0, a, turn.result.pairing.data(), &want));
    EnvActionOf(net, *env, 0, a, turn.result, 0, p.N, &got);
    for (int j = 0; j < 3; ++j)
      EXPECT_DOUBLE_EQ(got.velocity[j], want.velocity[j] - 0.125);
    EXPECT_EQ(got.power_option, 3);
    EXPECT_EQ(got.bandwidth_option, 2);
    ASSERT_TRUE(env->SubmitPairing(0, a, turn.result.pairing.data()).ok());
  }
}

// A residual base must have a deterministic action; the error names the
// field and the policies allowed.
TEST(PolicyTest, ResidualBaseMustBeDeterministic) {
  PolicyNetOptions o;
  o.obs_dim = 5;
  o.num_gus = 2;
  o.residual = "random";
  EXPECT_EQ(o.Validate().message(),
            "policy net: residual: 'random' has no deterministic action to "
            "add to (known: nearest, greedy, greedy-search, "
            "greedy-search:POWER,BANDWIDTH, greedy-search:own)");
  o.residual = "greedy-serch";
  EXPECT_EQ(o.Validate().message(),
            "policy net: residual: unknown 'greedy-serch' (known: nearest, "
            "greedy, greedy-search, greedy-search:POWER,BANDWIDTH, "
            "greedy-search:own)");
  o.residual = "greedy-search:even,far";
  EXPECT_NE(o.Validate().message().find("greedy-search:POWER,BANDWIDTH takes"),
            std::string::npos);
  for (const char* ok :
       {"nearest", "greedy", "greedy-search:even,even", "greedy-search:own"}) {
    o.residual = ok;
    EXPECT_TRUE(o.Validate().ok()) << ok;
    EXPECT_NE(PolicyNet(o).residual_base(), nullptr) << ok;
  }
}

}  // namespace
}  // namespace gamatr::rl
