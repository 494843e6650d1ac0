// Summary statistics over independent runs (seeds): the mean and the
// half-width of its two-sided 95 % confidence interval from Student's t
// distribution, mean +- t_{0.975, n-1} s / sqrt(n), s the sample standard
// deviation (n - 1 in the denominator).
// Thread safety: pure functions.
#ifndef GAMATR_COMMON_STATS_H_
#define GAMATR_COMMON_STATS_H_

#include <vector>

namespace gamatr {

struct MeanCi {
  int n = 0;
  double mean = 0;
  double half_width = 0;  // 0 for n < 2 (no interval)
};

MeanCi MeanWithCi95(const std::vector<double>& values);

// t_{0.975, dof}, dof >= 1 (1.96 in the limit).
double StudentT975(int dof);

}  // namespace gamatr

#endif  // GAMATR_COMMON_STATS_H_
