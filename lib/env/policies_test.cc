#include "env/policies.h"

#include <gtest/gtest.h>

namespace gamatr::env {
namespace {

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

}  // namespace
}  // namespace gamatr::env
