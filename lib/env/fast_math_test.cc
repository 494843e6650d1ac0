#include "env/fast_math.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

namespace gamatr::env {
namespace {

// Eigen's float tanh with the packets of this build's flags.
std::vector<float> EigenTanh(const std::vector<float>& x) {
  std::vector<float> y = x;
  Eigen::Map<Eigen::ArrayXf> a(y.data(), static_cast<Eigen::Index>(y.size()));
  a = a.tanh();
  return y;
}

TEST(TanhFloatsTest, SameBitsAsEigensTanhAndWithinItsErrorOfTheDoubleOne) {
  std::vector<float> x;
  // The edges: zero, the identity threshold, the clamp, saturation.
  for (float e : {0.0f, 0.0004f, 7.90531110763549805f, 20.0f, 1e30f}) {
    for (float s : {1.0f, -1.0f}) {
      x.push_back(s * e);
      x.push_back(s * std::nextafter(e, 0.0f));
      x.push_back(s * std::nextafter(e, 1e38f));
    }
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> wide(-12.0f, 12.0f);
  std::uniform_real_distribution<float> narrow(-0.01f, 0.01f);
  for (int i = 0; i < 200000; ++i) x.push_back(wide(rng));
  for (int i = 0; i < 20000; ++i) x.push_back(narrow(rng));
  // Odd lengths, so every clone's tail loop runs too.
  for (int n : {static_cast<int>(x.size()), 1, 7, 33}) {
    std::vector<float> part(x.begin(), x.begin() + n);
    const std::vector<float> want = EigenTanh(part);
    std::vector<float> got = part;
    TanhFloats(got.data(), n);
    ASSERT_EQ(std::memcmp(got.data(), want.data(), sizeof(float) * n), 0)
        << "n = " << n;
  }
  std::vector<float> got = x;
  TanhFloats(got.data(), static_cast<int>(got.size()));
  double worst = 0;
  for (size_t i = 0; i < x.size(); ++i)
    worst = std::max(worst, std::abs(got[i] - std::tanh(double{x[i]})));
  EXPECT_LT(worst, 5e-7);
}

// Units in the last place of `want` between got and want.
double UlpsOff(double got, long double want) {
  const double w = static_cast<double>(want);
  const double ulp = std::nextafter(std::abs(w), INFINITY) - std::abs(w);
  return static_cast<double>(std::abs(static_cast<long double>(got) - want) /
                             ulp);
}

TEST(Log2DoublesTest, WithinOneUlpOfTheExactValueAndTheSameBitsAtAnyPosition) {
  std::vector<double> x;
  // Powers of two, their neighbours and the mantissa split at sqrt(1/2).
  for (int e = -1022; e <= 1023; e += 7) {
    for (double m : {1.0, std::sqrt(0.5), std::sqrt(2.0)}) {
      const double v = std::ldexp(m, e);
      if (!std::isfinite(v) || v < DBL_MIN) continue;
      x.push_back(v);
      x.push_back(std::nextafter(v, 0.0));
      x.push_back(std::nextafter(v, INFINITY));
    }
  }
  x.push_back(1.0);
  x.push_back(DBL_MIN);
  x.push_back(DBL_MAX);
  std::mt19937_64 rng(11);
  // What the env takes it of: 1 + SNR, from just above 1 to about 1e12.
  std::uniform_real_distribution<double> exponent(-40.0, 40.0);
  for (int i = 0; i < 200000; ++i) x.push_back(1.0 + std::exp2(exponent(rng)));
  std::uniform_real_distribution<double> wide(-1000.0, 1000.0);
  for (int i = 0; i < 100000; ++i) x.push_back(std::exp2(wide(rng)));
  std::vector<double> got = x;
  Log2Doubles(got.data(), static_cast<int>(got.size()));
  double worst_exact = 0, worst_libm = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const long double want = std::log2(static_cast<long double>(x[i]));
    worst_exact = std::max(worst_exact, UlpsOff(got[i], want));
    worst_libm = std::max(
        worst_libm, UlpsOff(got[i], static_cast<long double>(std::log2(x[i]))));
  }
  EXPECT_LE(worst_exact, 1.0);
  EXPECT_LE(worst_libm, 1.0);
  // One element at a time, and odd lengths (every clone's tail loop): the
  // same bits as the whole array.
  for (size_t i = 0; i < 5000; ++i) {
    double one = x[i];
    Log2Doubles(&one, 1);
    ASSERT_EQ(std::memcmp(&one, &got[i], sizeof one), 0) << x[i];
  }
  for (int n : {3, 7, 33}) {
    std::vector<double> part(x.begin() + 100, x.begin() + 100 + n);
    Log2Doubles(part.data(), n);
    ASSERT_EQ(std::memcmp(part.data(), &got[100], sizeof(double) * n), 0);
  }
  // Inputs outside the positive normal range take std::log2, without
  // changing the others of the same call.
  std::vector<double> odd = {2.0,      0.0, -1.0, DBL_MIN / 4,
                             INFINITY, NAN, 8.0,  -0.0};
  std::vector<double> out = odd;
  Log2Doubles(out.data(), static_cast<int>(out.size()));
  for (size_t i = 0; i < odd.size(); ++i) {
    const double want = std::log2(odd[i]);
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(out[i])) << i;
    } else {
      EXPECT_EQ(out[i], want) << i;
    }
  }
}

}  // namespace
}  // namespace gamatr::env
