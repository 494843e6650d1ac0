#include "rl/batch.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace gamatr::rl
