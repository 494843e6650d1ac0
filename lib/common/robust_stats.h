// Aggregate statistics over runs that can tell algorithms apart with few
// seeds (Agarwal et al., "Deep RL at the Edge of the Statistical Precipice",
// NeurIPS 2021, the protocol of the rliable library):
//   - the interquartile mean (IQM): the mean of the middle 50 % of the
//     scores, trimming floor(n / 4) from each end of the n sorted scores
//     (scipy.stats.trim_mean(x, 0.25));
//   - stratified bootstrap confidence intervals: each replicate resamples,
//     with replacement, the runs of every task on their own (a task: one
//     scenario, or one UAV of a scenario) and recomputes the statistic; the
//     interval is the replicates' 2.5 and 97.5 percentiles;
//   - the probability of improvement P(X > Y): per task, the share of
//     pairs (x run, y run) with x > y, ties counting 1/2 (the Mann-Whitney
//     U statistic over n_x n_y), averaged over tasks.
// Scores are given as scores[task][run]; tasks may hold different numbers
// of runs but none may be empty. Replicates draw from a generator seeded by
// BootstrapOptions::seed only, so a report is reproducible.
// Thread safety: pure functions.
#ifndef GAMATR_COMMON_ROBUST_STATS_H_
#define GAMATR_COMMON_ROBUST_STATS_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "common/status.h"

namespace gamatr {

using TaskScores = std::vector<std::vector<double>>;  // [task][run]

// IQM of the pooled scores of every task (NaN if there are none).
double InterquartileMean(const TaskScores& scores);
double InterquartileMean(const std::vector<double>& scores);

// P(X > Y) over the tasks both have (X and Y: the same number of tasks).
double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y);

struct BootstrapOptions {
  int replicates = 2000;  // resamples; >= 100
  uint64_t seed = 1;      // of the resampling generator
  Status Validate() const;
};

struct IntervalEstimate {
  double point = 0;  // the statistic on the sample itself
  double lo = 0;     // 2.5 percentile of the replicates
  double hi = 0;     // 97.5 percentile of the replicates
};

// The statistic of `scores` and its stratified-bootstrap 95 % interval.
Status StratifiedBootstrap(
    const TaskScores& scores,
    const std::function<double(const TaskScores&)>& statistic,
    const BootstrapOptions& options, IntervalEstimate* out);

// P(X > Y) and its interval, X's and Y's runs resampled independently
// within each task.
Status ProbabilityOfImprovementCi(const TaskScores& x, const TaskScores& y,
                                  const BootstrapOptions& options,
                                  IntervalEstimate* out);

// The share of x (pooled over tasks) strictly above each threshold: the
// run-score distribution of a performance profile.
std::vector<double> ScoreDistribution(const TaskScores& scores,
                                      const std::vector<double>& thresholds);

}  // namespace gamatr

#endif  // GAMATR_COMMON_ROBUST_STATS_H_
