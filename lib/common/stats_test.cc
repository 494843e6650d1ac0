#include "common/stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gamatr {
namespace {

TEST(StatsTest, MeanAndCiByHand) {
  // 2, 4, 9: mean 5, s^2 = (9 + 1 + 16) / 2 = 13, half-width
  // 4.3027 * sqrt(13 / 3) = 4.3027 * 2.0816660 = 8.956785...
  MeanCi r = MeanWithCi95({2.0, 4.0, 9.0});
  EXPECT_EQ(r.n, 3);
  EXPECT_DOUBLE_EQ(r.mean, 5.0);
  EXPECT_NEAR(r.half_width, 4.3027 * std::sqrt(13.0 / 3.0), 1e-12);
  EXPECT_NEAR(r.half_width, 8.956785, 1e-5);
  // Five seeds: dof 4, t = 2.7764.
  MeanCi f = MeanWithCi95({1, 2, 3, 4, 5});
  EXPECT_NEAR(f.half_width, 2.7764 * std::sqrt(2.5) / std::sqrt(5.0), 1e-12);
}

TEST(StatsTest, DegenerateSamples) {
  EXPECT_EQ(MeanWithCi95({}).n, 0);
  MeanCi one = MeanWithCi95({7.5});
  EXPECT_DOUBLE_EQ(one.mean, 7.5);
  EXPECT_EQ(one.half_width, 0.0);
  EXPECT_EQ(MeanWithCi95({3, 3, 3}).half_width, 0.0);
  EXPECT_DOUBLE_EQ(StudentT975(1), 12.7062);
  EXPECT_DOUBLE_EQ(StudentT975(1000), 1.96);
}

}  // namespace
}  // namespace gamatr
