#include "env/fast_math.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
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

}  // namespace
}  // namespace gamatr::env
