#include "env/policies.h"

#include <gtest/gtest.h>

namespace gamatr::env {
namespace {

TEST(PoliciesTest, UnknownPolicyIsAnError) {
  std::unique_ptr<Policy> p;
  Status s = MakeBuiltinPolicy("greedy", &p);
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

}  // namespace
}  // namespace gamatr::env
