#include "env/policies.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>

#include "env/channel.h"

namespace gamatr::env {
namespace {

// One env of `p` with the run seed `seed`, reset to episode 0 (null if
// the params are bad).
std::unique_ptr<BatchEnv> OneEnv(const EnvParams& p, uint64_t seed) {
  BatchEnv::Options o;
  o.params = p;
  o.seed = seed;
  std::unique_ptr<BatchEnv> env;
  if (!BatchEnv::Create(o, &env).ok()) return nullptr;
  env->Reset(0, 0);
  return env;
}

// Agent a's turn at step t: its pairing (satisfying `mask`) into `pairing`
// and its action into `action`.
using Turn = std::function<void(int t, int a, const PairingMask& mask,
                                uint8_t* pairing, AgentAction* action)>;

// Plays env 0 of `env` for T_max steps: every agent's turn in the step's
// order, its pairing submitted, then the step advanced with every action.
void PlaySteps(BatchEnv* env, const Turn& turn) {
  const EnvParams& p = env->params();
  std::vector<uint8_t> allowed(p.N), pairing(p.N);
  std::vector<AgentAction> acts(p.M);
  for (int t = 0; t < p.T_max; ++t) {
    for (int k = 0; k < p.M; ++k) {
      const int a = env->Order(0)[k];
      PairingMask mask;
      mask.allowed = allowed.data();
      ASSERT_TRUE(env->Mask(0, a, &mask).ok());
      AgentAction act;
      act.agent = a;
      turn(t, a, mask, pairing.data(), &act);
      if (::testing::Test::HasFatalFailure()) return;
      ASSERT_EQ(act.agent, a);
      acts[a] = act;
      ASSERT_TRUE(env->SubmitPairing(0, a, pairing.data()).ok());
    }
    ASSERT_TRUE(env->Advance(0, acts.data(), p.M).ok());
  }
}

TEST(PoliciesTest, UnknownPolicyIsAnError) {
  std::unique_ptr<Policy> p;
  Status s = MakeBuiltinPolicy("no-such-policy", &p);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("policy:", 0), 0u);
}

TEST(PoliciesTest, RolloutsAreDeterministicAndNearestBeatsRandom) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-3x9", {{"T_max", "200"}}, &p).ok());
  std::unique_ptr<Policy> rnd, near;
  ASSERT_TRUE(MakeBuiltinPolicy("random", &rnd).ok());
  ASSERT_TRUE(MakeBuiltinPolicy("nearest", &near).ok());
  RolloutResult a, b, c;
  ASSERT_TRUE(RunRollout(p, 3, *rnd, 4, 2, &a).ok());
  ASSERT_TRUE(RunRollout(p, 3, *rnd, 4, 2, &b).ok());
  ASSERT_TRUE(RunRollout(p, 3, *near, 4, 2, &c).ok());
  EXPECT_EQ(a.mean_episode_reward, b.mean_episode_reward);
  EXPECT_EQ(a.uav_steps, 4 * 200 * 3);
  double sr = 0, sn = 0;
  for (int m = 0; m < 3; ++m) {
    sr += a.mean_episode_reward[m];
    sn += c.mean_episode_reward[m];
  }
  EXPECT_GT(sn, sr);
}

TEST(PoliciesTest, RolloutCountsPairedGusPerAgent) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-3x9", {{"T_max", "100"}}, &p).ok());
  std::unique_ptr<Policy> greedy, rnd;
  ASSERT_TRUE(MakeBuiltinPolicy("greedy", &greedy).ok());
  ASSERT_TRUE(MakeBuiltinPolicy("random", &rnd).ok());
  RolloutResult g, r;
  ASSERT_TRUE(RunRollout(p, 5, *greedy, 2, 2, &g).ok());
  ASSERT_TRUE(RunRollout(p, 5, *rnd, 2, 2, &r).ok());
  // Greedy: the first two agents take one GU each, the last the other seven.
  ASSERT_EQ(g.mean_paired_gus.size(), 3u);
  EXPECT_DOUBLE_EQ(g.mean_paired_gus[0], 1.0);
  EXPECT_DOUBLE_EQ(g.mean_paired_gus[1], 1.0);
  EXPECT_DOUBLE_EQ(g.mean_paired_gus[2], 7.0);
  // Random: every GU is served by exactly one UAV at every step.
  EXPECT_NEAR(
      r.mean_paired_gus[0] + r.mean_paired_gus[1] + r.mean_paired_gus[2], 9.0,
      1e-9);
  EXPECT_GE(r.mean_paired_gus[2], 1.0);
  // One GU from right above is worth more than any share of several.
  EXPECT_GT(g.mean_episode_reward[0], 2 * r.mean_episode_reward[0]);
  EXPECT_LT(g.mean_episode_reward[2], g.mean_episode_reward[0]);
}

TEST(PoliciesTest, GreedySearchPairsAsGreedyAndServesTheLastAgentBetter) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-2x8", {{"T_max", "200"}}, &p).ok());
  std::unique_ptr<Policy> greedy, search;
  ASSERT_TRUE(MakeBuiltinPolicy("greedy", &greedy).ok());
  ASSERT_TRUE(MakeBuiltinPolicy("greedy-search", &search).ok());
  RolloutResult g, s;
  ASSERT_TRUE(RunRollout(p, 5, *greedy, 2, 2, &g).ok());
  ASSERT_TRUE(RunRollout(p, 5, *search, 2, 2, &s).ok());
  EXPECT_EQ(s.mean_paired_gus, g.mean_paired_gus);
  // The last agent's seven GUs: searching the flight and options beats
  // flying to their centroid with even shares.
  EXPECT_GT(s.mean_episode_reward[1], g.mean_episode_reward[1]);
}

// greedy-search's choice is the first best of UavRates over its grid of
// flights and the four option pairs, by a search written out here: the
// search's shared distances, shares and one log2 call change no bit.
TEST(PoliciesTest, GreedySearchKeepsTheBestOfUavRatesOverItsGrid) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-3x9", {{"T_max", "30"}}, &p).ok());
  std::unique_ptr<BatchEnv> env = OneEnv(p, 21);
  ASSERT_NE(env, nullptr);
  std::unique_ptr<Policy> search;
  ASSERT_TRUE(MakeBuiltinPolicy("greedy-search", &search).ok());
  const ChannelConsts k(p);
  const AllocOption opts[2] = {AllocOption::kEven, AllocOption::kDistance};
  int checked = 0;
  PlaySteps(env.get(), [&](int t, int a, const PairingMask& mask,
                           uint8_t* pairing, AgentAction* act) {
    search->Decide(*env, 0, a, mask, pairing, act);
    std::vector<double> gxy;
    for (int n = 0; n < p.N; ++n) {
      if (!pairing[n]) continue;
      gxy.push_back(env->GuPos(0, n)[0]);
      gxy.push_back(env->GuPos(0, n)[1]);
    }
    const int s = static_cast<int>(gxy.size() / 2);
    const double* me = env->UavPos(0, a);
    const double reach = p.v_uav_max * p.decision_interval_s;
    // The search keeps FlyToCentroid's climb or descent.
    const double z =
        std::clamp(me[2] + act->velocity[2] * reach, p.z_min_m, p.z_max_m);
    std::vector<double> work(4 * s), rates(s);
    double best = -std::numeric_limits<double>::infinity();
    AgentAction want;
    for (int ix = -10; ix <= 10; ++ix)
      for (int iy = -10; iy <= 10; ++iy)
        for (AllocOption po : opts)
          for (AllocOption bo : opts) {
            const double u[3] = {std::clamp(me[0] + ix * reach / 10,
                                            -p.area_half_m, p.area_half_m),
                                 std::clamp(me[1] + iy * reach / 10,
                                            -p.area_half_m, p.area_half_m),
                                 z};
            const UavRatesResult r =
                UavRates(p, k, u, gxy.data(), s, po, bo, nullptr, nullptr,
                         work.data(), rates.data());
            if (r.reward > best) {
              best = r.reward;
              want.velocity[0] = ix / 10.0;
              want.velocity[1] = iy / 10.0;
              want.power_option = static_cast<int>(po);
              want.bandwidth_option = static_cast<int>(bo);
            }
          }
    ASSERT_EQ(act->velocity[0], want.velocity[0]) << "t " << t;
    ASSERT_EQ(act->velocity[1], want.velocity[1]) << "t " << t;
    ASSERT_EQ(act->power_option, want.power_option) << "t " << t;
    ASSERT_EQ(act->bandwidth_option, want.bandwidth_option) << "t " << t;
    checked += s > 1;
  });
  EXPECT_EQ(checked, p.T_max);  // the last mover's many GUs, every step
}

// greedy-search:P,B searches the flight with its options fixed: every
// step of the last agent uses them, and with both options allowed the
// search is greedy-search itself.
TEST(PoliciesTest, GreedySearchWithFixedOptionsUsesOnlyThose) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-2x8", {{"T_max", "50"}}, &p).ok());
  std::unique_ptr<BatchEnv> env = OneEnv(p, 9);
  ASSERT_NE(env, nullptr);
  std::unique_ptr<Policy> even, dist, full;
  ASSERT_TRUE(MakeBuiltinPolicy("greedy-search:even,even", &even).ok());
  ASSERT_TRUE(MakeBuiltinPolicy("greedy-search:distance,even", &dist).ok());
  ASSERT_TRUE(MakeBuiltinPolicy("greedy-search", &full).ok());
  int distance_steps = 0;
  PlaySteps(env.get(), [&](int, int a, const PairingMask& mask,
                           uint8_t* pairing, AgentAction* act) {
    AgentAction ae, ad;
    even->Decide(*env, 0, a, mask, pairing, &ae);
    dist->Decide(*env, 0, a, mask, pairing, &ad);
    full->Decide(*env, 0, a, mask, pairing, act);
    EXPECT_EQ(ae.power_option, static_cast<int>(AllocOption::kEven));
    EXPECT_EQ(ae.bandwidth_option, static_cast<int>(AllocOption::kEven));
    EXPECT_EQ(ad.power_option, static_cast<int>(AllocOption::kDistance));
    EXPECT_EQ(ad.bandwidth_option, static_cast<int>(AllocOption::kEven));
    distance_steps +=
        act->power_option == static_cast<int>(AllocOption::kDistance);
  });
  // The unrestricted search does pick the distance shares: the
  // restriction is a real one.
  EXPECT_GT(distance_steps, 0);
  for (const char* bad :
       {"greedy-search:", "greedy-search:even", "greedy-search:even,random",
        "greedy-search:x,even", "greedy-search:even,even,even"}) {
    std::unique_ptr<Policy> q;
    const Status s = MakeBuiltinPolicy(bad, &q);
    EXPECT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.message().find("greedy-search:POWER,BANDWIDTH"),
              std::string::npos)
        << bad << ": " << s.message();
  }
}

// Complete flies a given pairing as Decide flies its own: on Decide's
// pairing the two actions are the same, for every agent of an episode and
// every policy with a deterministic action; random has none.
TEST(PoliciesTest, CompleteFliesAGivenPairingAsDecideDoes) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-3x9", {{"T_max", "30"}}, &p).ok());
  for (const char* name :
       {"nearest", "greedy", "greedy-search", "greedy-search:even,even"}) {
    SCOPED_TRACE(name);
    std::unique_ptr<BatchEnv> env = OneEnv(p, 4);
    ASSERT_NE(env, nullptr);
    std::unique_ptr<Policy> pol;
    ASSERT_TRUE(MakeResidualBase(name, &pol).ok());
    PlaySteps(env.get(), [&](int, int a, const PairingMask& mask,
                             uint8_t* pairing, AgentAction* act) {
      AgentAction c;
      pol->Decide(*env, 0, a, mask, pairing, act);
      c.agent = a;
      ASSERT_TRUE(pol->Complete(*env, 0, a, pairing, &c));
      for (int j = 0; j < 3; ++j) EXPECT_EQ(c.velocity[j], act->velocity[j]);
      EXPECT_EQ(c.power_option, act->power_option);
      EXPECT_EQ(c.bandwidth_option, act->bandwidth_option);
    });
    // A pairing of nobody (which no mask allows) still gives a finite
    // action: hover, even shares.
    std::vector<uint8_t> none(p.N, 0);
    AgentAction c;
    ASSERT_TRUE(pol->Complete(*env, 0, 0, none.data(), &c));
    for (double v : c.velocity) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(c.velocity[0], 0.0);
    EXPECT_EQ(c.velocity[1], 0.0);
  }
  // greedy-search:own flies the options in the action as
  // greedy-search:POWER,BANDWIDTH flies its own, and keeps them; random's
  // and mixed's are flown as even's and distance's.
  {
    std::unique_ptr<BatchEnv> env = OneEnv(p, 4);
    ASSERT_NE(env, nullptr);
    std::unique_ptr<Policy> own, fixed, greedy;
    ASSERT_TRUE(MakeResidualBase("greedy-search:own", &own).ok());
    ASSERT_TRUE(own->FliesGivenOptions());
    ASSERT_TRUE(MakeBuiltinPolicy("greedy", &greedy).ok());
    EXPECT_FALSE(greedy->FliesGivenOptions());
    ASSERT_TRUE(MakeBuiltinPolicy("greedy-search:distance,even", &fixed).ok());
    std::vector<uint8_t> allowed(p.N), pairing(p.N);
    const int a = env->Order(0)[0];
    PairingMask mask;
    mask.allowed = allowed.data();
    ASSERT_TRUE(env->Mask(0, a, &mask).ok());
    AgentAction want;
    fixed->Decide(*env, 0, a, mask, pairing.data(), &want);
    for (const int power : {3, 4}) {  // distance, mixed
      AgentAction got;
      got.agent = a;
      got.power_option = power;
      got.bandwidth_option = 1;  // random: flown as even
      ASSERT_TRUE(own->Complete(*env, 0, a, pairing.data(), &got));
      for (int j = 0; j < 3; ++j) EXPECT_EQ(got.velocity[j], want.velocity[j]);
      EXPECT_EQ(got.power_option, power);
      EXPECT_EQ(got.bandwidth_option, 1);
    }
  }
  std::unique_ptr<Policy> rnd;
  ASSERT_TRUE(MakeBuiltinPolicy("random", &rnd).ok());
  std::vector<uint8_t> one(9, 0);
  one[0] = 1;
  std::unique_ptr<BatchEnv> env = OneEnv(p, 0);
  ASSERT_NE(env, nullptr);
  AgentAction c;
  EXPECT_FALSE(rnd->Complete(*env, 0, 0, one.data(), &c));
  std::unique_ptr<Policy> q;
  EXPECT_EQ(
      MakeResidualBase("random", &q).message().rfind("'random' has no", 0), 0u);
  EXPECT_EQ(
      MakeResidualBase("oracle", &q).message().rfind("unknown 'oracle'", 0),
      0u);
}

}  // namespace
}  // namespace gamatr::env
