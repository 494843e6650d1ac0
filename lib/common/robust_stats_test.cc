#include "common/robust_stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace gamatr {
namespace {

TEST(RobustStatsTest, InterquartileMeanByHand) {
  // 8 runs: trim 2 from each end, the mean of 3, 4, 5, 6.
  EXPECT_DOUBLE_EQ(
      InterquartileMean(std::vector<double>{8, 1, 7, 2, 6, 3, 5, 4}), 4.5);
  // 5 runs: trim floor(5 / 4) = 1 from each end: (2 + 3 + 10) / 3.
  EXPECT_DOUBLE_EQ(InterquartileMean(std::vector<double>{10, 1, 3, 2, 100}),
                   5.0);
  // Fewer than 4: no trimming.
  EXPECT_DOUBLE_EQ(InterquartileMean(std::vector<double>{1, 2, 6}), 3.0);
  EXPECT_TRUE(std::isnan(InterquartileMean(std::vector<double>{})));
  // Tasks are pooled: {0, 0} and {10, 10} -> 0, 0, 10, 10 -> (0 + 10) / 2.
  EXPECT_DOUBLE_EQ(InterquartileMean(TaskScores{{0, 0}, {10, 10}}), 5.0);
}

TEST(RobustStatsTest, ProbabilityOfImprovementByHand) {
  // Better on every pair: 1.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{5, 6, 7}}, {{1, 2, 3}}), 1.0);
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{1, 2, 3}}, {{5, 6, 7}}), 0.0);
  // x {1, 2}, y {1.5, 3}: of the 4 pairs only 2 > 1.5 wins.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{1, 2}}, {{1.5, 3}}), 0.25);
  // Ties count a half.
  EXPECT_DOUBLE_EQ(ProbabilityOfImprovement({{1}}, {{1}}), 0.5);
  // Averaged over tasks: 1 on the first, 0.25 on the second.
  EXPECT_DOUBLE_EQ(
      ProbabilityOfImprovement({{5, 6}, {1, 2}}, {{1, 2}, {1.5, 3}}), 0.625);
}

TEST(RobustStatsTest, BootstrapOfTheMeanOfThreeRuns) {
  // The 27 equally likely resamples of {1, 2, 3} have means from 1 (one
  // resample, 3.7 %) to 3 (3.7 %): the 2.5 and 97.5 percentiles are the
  // extremes, and the replicates' median is the mean 2.
  BootstrapOptions o;
  o.replicates = 20000;
  auto mean = [](const TaskScores& s) {
    double sum = 0;
    for (double x : s[0]) sum += x;
    return sum / s[0].size();
  };
  IntervalEstimate e;
  ASSERT_TRUE(StratifiedBootstrap({{1, 2, 3}}, mean, o, &e).ok());
  EXPECT_DOUBLE_EQ(e.point, 2.0);
  EXPECT_DOUBLE_EQ(e.lo, 1.0);
  EXPECT_DOUBLE_EQ(e.hi, 3.0);
  // Of {0, 10}, the mean of a resample is 0 (25 %), 5 (50 %) or 10 (25 %).
  ASSERT_TRUE(StratifiedBootstrap({{0, 10}}, mean, o, &e).ok());
  EXPECT_DOUBLE_EQ(e.lo, 0.0);
  EXPECT_DOUBLE_EQ(e.hi, 10.0);
  // The same seed, the same interval; another seed still the extremes.
  IntervalEstimate again;
  ASSERT_TRUE(StratifiedBootstrap({{0, 10}}, mean, o, &again).ok());
  EXPECT_EQ(again.lo, e.lo);
  EXPECT_EQ(again.hi, e.hi);
}

TEST(RobustStatsTest, BootstrapIsStratifiedByTask) {
  // Resampling within each task keeps {0, 0} and {10, 10} apart: every
  // replicate's pooled IQM is 5, so the interval has no width. Pooled
  // resampling would often draw four 0s or four 10s.
  IntervalEstimate e;
  ASSERT_TRUE(StratifiedBootstrap(
                  {{0, 0}, {10, 10}},
                  [](const TaskScores& s) { return InterquartileMean(s); },
                  BootstrapOptions{}, &e)
                  .ok());
  EXPECT_DOUBLE_EQ(e.point, 5.0);
  EXPECT_DOUBLE_EQ(e.lo, 5.0);
  EXPECT_DOUBLE_EQ(e.hi, 5.0);
}

TEST(RobustStatsTest, ProbabilityOfImprovementInterval) {
  // Better on every seed: P = 1 in every replicate.
  IntervalEstimate e;
  ASSERT_TRUE(ProbabilityOfImprovementCi({{5, 6, 7, 8, 9}}, {{1, 2, 3, 4, 4.5}},
                                         BootstrapOptions{}, &e)
                  .ok());
  EXPECT_DOUBLE_EQ(e.point, 1.0);
  EXPECT_DOUBLE_EQ(e.lo, 1.0);
  EXPECT_DOUBLE_EQ(e.hi, 1.0);
  // Overlapping samples: the point inside the interval, which is inside
  // [0, 1] and has width.
  ASSERT_TRUE(ProbabilityOfImprovementCi({{1, 3, 5, 7, 9}}, {{2, 4, 6, 8, 10}},
                                         BootstrapOptions{}, &e)
                  .ok());
  EXPECT_DOUBLE_EQ(e.point, 0.4);  // 10 of 25 pairs
  EXPECT_LT(e.lo, e.point);
  EXPECT_GT(e.hi, e.point);
  EXPECT_GE(e.lo, 0.0);
  EXPECT_LE(e.hi, 1.0);
}

TEST(RobustStatsTest, BadInputIsNamed) {
  IntervalEstimate e;
  BootstrapOptions few;
  few.replicates = 10;
  auto id = [](const TaskScores&) { return 0.0; };
  Status s = StratifiedBootstrap({{1}}, id, few, &e);
  EXPECT_EQ(s.message(), "replicates: must be >= 100");
  s = StratifiedBootstrap({{1}, {}}, id, BootstrapOptions{}, &e);
  EXPECT_EQ(s.message(), "scores: task 1 has no run");
  s = ProbabilityOfImprovementCi({{1}}, {{1}, {2}}, BootstrapOptions{}, &e);
  EXPECT_EQ(s.message(), "x, y: different numbers of tasks");
}

TEST(RobustStatsTest, ScoreDistribution) {
  // 4 runs over two tasks; shares strictly above each threshold.
  const std::vector<double> d =
      ScoreDistribution({{0.5, 1.0}, {1.5, 2.0}}, {0.0, 1.0, 1.9, 2.0});
  ASSERT_EQ(d.size(), 4u);
  EXPECT_DOUBLE_EQ(d[0], 1.0);
  EXPECT_DOUBLE_EQ(d[1], 0.5);
  EXPECT_DOUBLE_EQ(d[2], 0.25);
  EXPECT_DOUBLE_EQ(d[3], 0.0);
}

}  // namespace
}  // namespace gamatr
