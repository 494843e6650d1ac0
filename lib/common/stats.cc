#include "common/stats.h"

#include <cmath>

namespace gamatr {

double StudentT975(int dof) {
  // Two-sided 95 % quantiles for 1..30 degrees of freedom.
  static const double kT[30] = {
      12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060,
      2.2622,  2.2281, 2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199,
      2.1098,  2.1009, 2.0930, 2.0860, 2.0796, 2.0739, 2.0687, 2.0639,
      2.0595,  2.0555, 2.0518, 2.0484, 2.0452, 2.0423};
  if (dof < 1) return 0.0;
  if (dof <= 30) return kT[dof - 1];
  if (dof <= 40) return 2.0211;
  if (dof <= 60) return 2.0003;
  if (dof <= 120) return 1.9799;
  return 1.9600;
}

MeanCi MeanWithCi95(const std::vector<double>& v) {
  MeanCi r;
  r.n = static_cast<int>(v.size());
  if (r.n == 0) return r;
  double sum = 0;
  for (double x : v) sum += x;
  r.mean = sum / r.n;
  if (r.n < 2) return r;
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  const double s = std::sqrt(ss / (r.n - 1));
  r.half_width = StudentT975(r.n - 1) * s / std::sqrt(static_cast<double>(r.n));
  return r;
}

}  // namespace gamatr
