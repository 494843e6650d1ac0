#include "rl/batch.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace gamatr::rl {
namespace {

TEST(BatchTest, MeanEpisodeRewardAndPairedGusPerAgent) {
  RolloutBatch b;
  b.Resize(/*T=*/2, /*E=*/2, /*M=*/2, /*N=*/4, /*D=*/1);
  // Agent 0 takes one GU at every step; agent 1 takes three, then two.
  for (int t = 0; t < 2; ++t)
    for (int e = 0; e < 2; ++e) {
      uint8_t* p0 = &b.pairing[b.StepIndex(t, e, 0) * b.N];
      uint8_t* p1 = &b.pairing[b.StepIndex(t, e, 1) * b.N];
      p0[e] = 1;
      for (int n = 0; n < 4; ++n) p1[n] = n != e && !(t == 1 && n == 3 - e);
      b.reward[b.StepIndex(t, e, 0)] = 1.0f + t;
      b.reward[b.StepIndex(t, e, 1)] = 0.5f;
    }
  std::vector<double> gus = b.MeanPairedGus();
  ASSERT_EQ(gus.size(), 2u);
  EXPECT_DOUBLE_EQ(gus[0], 1.0);
  EXPECT_DOUBLE_EQ(gus[1], 2.5);
  std::vector<double> r = b.MeanEpisodeReward();
  EXPECT_DOUBLE_EQ(r[0], 3.0);
  EXPECT_DOUBLE_EQ(r[1], 1.0);
}

TEST(BatchTest, SystemRewardByHand) {
  RolloutBatch b;
  b.Resize(/*T=*/1, /*E=*/1, /*M=*/2, /*N=*/3, /*D=*/1);
  // Agent 0 serves GU 0 at 10 Mbit/s; agent 1 serves GUs 1 and 2 at 2 and 6
  // (mean 4, population std 2). Over all three: mean 6, variance
  // (16 + 16 + 0) / 3, reward 6 - 0.5 sqrt(32 / 3) = 4.3670068381445...
  b.pairing = {1, 0, 0, 0, 1, 1};
  b.mean_rate = {10.0f, 4.0f};
  b.std_rate = {0.0f, 2.0f};
  b.reward = {10.0f, 3.0f};
  ApplySystemReward(0.5, &b);
  const float want = static_cast<float>(6.0 - 0.5 * std::sqrt(32.0 / 3.0));
  EXPECT_EQ(b.reward[0], want);
  EXPECT_EQ(b.reward[1], want);
  EXPECT_NEAR(b.reward[0], 4.3670068, 1e-6);
}

TEST(BatchTest, MinibatchOrderIsASeededPermutation) {
  const std::vector<int64_t> a = MinibatchOrder(7, 3, 1, 1000);
  std::vector<int64_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (int64_t u = 0; u < 1000; ++u) ASSERT_EQ(sorted[u], u);
  EXPECT_EQ(MinibatchOrder(7, 3, 1, 1000), a);
  int moved = 0;
  for (int64_t u = 0; u < 1000; ++u) moved += a[u] != u;
  EXPECT_GT(moved, 900);
  EXPECT_NE(MinibatchOrder(8, 3, 1, 1000), a);
  EXPECT_NE(MinibatchOrder(7, 4, 1, 1000), a);
  EXPECT_NE(MinibatchOrder(7, 3, 2, 1000), a);
  EXPECT_EQ(MinibatchOrder(7, 3, 1, 1), std::vector<int64_t>{0});
  EXPECT_TRUE(MinibatchOrder(7, 3, 1, 0).empty());
}

}  // namespace
}  // namespace gamatr::rl
