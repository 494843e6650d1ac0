#include "rl/gae.h"

#include <gtest/gtest.h>

namespace gamatr::rl {
namespace {

TEST(GaeTest, MatchesHandComputedExampleWithTimeLimitCut) {
  // Two episodes in one row of 4 steps; the first is cut by the time limit
  // after step 1 (bootstrapped with V(final) = 10), the second after step 3
  // (V(final) = 4). gamma = 0.5, lambda = 0.5.
  torch::Tensor r = torch::tensor({1.0, 2.0, 3.0, 4.0}, torch::kFloat64);
  torch::Tensor v = torch::tensor({0.5, 1.0, 2.0, 1.5}, torch::kFloat64);
  torch::Tensor nv = torch::tensor({1.0, 10.0, 1.5, 4.0}, torch::kFloat64);
  torch::Tensor term = torch::zeros({4}, torch::kFloat64);
  torch::Tensor end = torch::tensor({0.0, 1.0, 0.0, 1.0}, torch::kFloat64);
  GaeResult g = Gae(r, v, nv, term, end, 0.5, 0.5);
  // delta = r + 0.5 nv - v = {1.0, 6.0, 1.75, 4.5}
  // A3 = 4.5; A2 = 1.75 + 0.25 * 4.5 = 2.875; A1 = 6 (cut); A0 = 1 + 0.25 * 6
  // = 2.5
  EXPECT_DOUBLE_EQ(g.advantages[3].item<double>(), 4.5);
  EXPECT_DOUBLE_EQ(g.advantages[2].item<double>(), 2.875);
  EXPECT_DOUBLE_EQ(g.advantages[1].item<double>(), 6.0);
  EXPECT_DOUBLE_EQ(g.advantages[0].item<double>(), 2.5);
  EXPECT_DOUBLE_EQ(g.returns[0].item<double>(), 3.0);
  // A true terminal instead of a cut drops the bootstrap: delta1 = 2 - 1 = 1.
  term[1] = 1.0;
  GaeResult t = Gae(r, v, nv, term, end, 0.5, 0.5);
  EXPECT_DOUBLE_EQ(t.advantages[1].item<double>(), 1.0);
  EXPECT_DOUBLE_EQ(t.advantages[0].item<double>(), 1.0 + 0.25 * 1.0);
}

TEST(GaeTest, RolloutCutBootstrapsFromTheObservationAfterTheWindow) {
  // One episode of 4 steps collected in two windows of 2 (rollout_steps 2).
  // r = {1, 2, 3, 4}, V(s_0..s_4) = {0.5, 1, 2, 1.5, 4}, gamma = lambda =
  // 0.5. The learner feeds each window with episode_end at its last step and
  // next_values from the window's final observation.
  torch::Tensor w1 = Gae(torch::tensor({1.0, 2.0}, torch::kFloat64),
                         torch::tensor({0.5, 1.0}, torch::kFloat64),
                         torch::tensor({1.0, 2.0}, torch::kFloat64),
                         torch::zeros({2}, torch::kFloat64),
                         torch::tensor({0.0, 1.0}, torch::kFloat64), 0.5, 0.5)
                         .advantages;
  torch::Tensor w2 = Gae(torch::tensor({3.0, 4.0}, torch::kFloat64),
                         torch::tensor({2.0, 1.5}, torch::kFloat64),
                         torch::tensor({1.5, 4.0}, torch::kFloat64),
                         torch::zeros({2}, torch::kFloat64),
                         torch::tensor({0.0, 1.0}, torch::kFloat64), 0.5, 0.5)
                         .advantages;
  // Window 1: delta = {1 + 0.5 - 0.5, 2 + 1 - 1} = {1, 2}; the cut keeps the
  // bootstrap V(s_2) = 2: A1 = 2, A0 = 1 + 0.25 * 2 = 1.5.
  EXPECT_DOUBLE_EQ(w1[1].item<double>(), 2.0);
  EXPECT_DOUBLE_EQ(w1[0].item<double>(), 1.5);
  // Window 2: delta = {3 + 0.75 - 2, 4 + 2 - 1.5} = {1.75, 4.5}: A3 = 4.5,
  // A2 = 1.75 + 0.25 * 4.5 = 2.875, as in the uncut episode.
  EXPECT_DOUBLE_EQ(w2[1].item<double>(), 4.5);
  EXPECT_DOUBLE_EQ(w2[0].item<double>(), 2.875);
  // Uncut, A1 would carry 0.25 * A2: the window truncates the lambda sum but
  // not the one-step bootstrap.
  torch::Tensor whole =
      Gae(torch::tensor({1.0, 2.0, 3.0, 4.0}, torch::kFloat64),
          torch::tensor({0.5, 1.0, 2.0, 1.5}, torch::kFloat64),
          torch::tensor({1.0, 2.0, 1.5, 4.0}, torch::kFloat64),
          torch::zeros({4}, torch::kFloat64),
          torch::tensor({0.0, 0.0, 0.0, 1.0}, torch::kFloat64), 0.5, 0.5)
          .advantages;
  EXPECT_DOUBLE_EQ(whole[1].item<double>(), 2.0 + 0.25 * 2.875);
  EXPECT_DOUBLE_EQ(whole[2].item<double>(), w2[0].item<double>());
}

TEST(GaeTest, ValueNormTracksMeanAndVariance) {
  ValueNorm vn(2, /*beta=*/0.9);
  torch::Tensor x =
      torch::stack({torch::full({1000}, 3.0), torch::randn({1000}) * 2 + 5}, 1);
  for (int i = 0; i < 200; ++i) vn->Update(x);
  EXPECT_NEAR(vn->Mean()[0].item<double>(), 3.0, 1e-6);
  EXPECT_NEAR(vn->Mean()[1].item<double>(),
              x.select(1, 1).mean().item<double>(), 1e-4);
  EXPECT_NEAR(vn->Var()[1].item<double>(),
              x.select(1, 1).var(false).item<double>(), 1e-3);
  torch::Tensor y = torch::tensor({{3.0, 7.0}});
  EXPECT_TRUE(
      torch::allclose(vn->Denormalize(vn->Normalize(y)), y, 1e-6, 1e-6));
}

}  // namespace
}  // namespace gamatr::rl
