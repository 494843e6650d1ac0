#include "env/channel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace gamatr::env {
namespace {

// Hand-computed from the SPEC formulas (f_c = 2 GHz, eta = 1 dB,
// n0 = 1e-17 W/Hz):
//   d = 100 m: 20 log10(4 pi 2e9 100 / 299792458) + 1 = 79.468383135163 dB
//   5 mW, 15 MHz at 100 m: Prx = 5.651083062411e-11 W,
//   rate = 15e6 log2(1 + Prx / (1e-17 * 15e6)) = 6918824.192881 bit/s
TEST(ChannelTest, PathLossMatchesHandComputation) {
  EnvParams p;
  EXPECT_NEAR(PathLossDb(p, 100.0), 79.468383135163, 1e-9);
  EXPECT_NEAR(PathLossDb(p, std::sqrt(30. * 30 + 40 * 40 + 50 * 50)),
              76.45808317852318, 1e-9);
}

TEST(ChannelTest, ReceivedPowerAndRateMatchHandComputation) {
  EnvParams p;
  EXPECT_NEAR(ReceivedPowerW(p, 0.005, 100.0) / 5.651083062411399e-11, 1.0,
              1e-12);
  EXPECT_NEAR(RateBps(p, 0.005, 15e6, 100.0), 6918824.192881423, 1e-3);
  ChannelConsts k(p);
  EXPECT_NEAR(FastRateBps(k, 0.005, 15e6, 100.0 * 100.0), 6918824.192881423,
              1e-3);
  EXPECT_EQ(RateBps(p, 0.005, 0.0, 100.0), 0.0);
}

TEST(ChannelTest, UavRatesAndRewardMatchHandComputation) {
  // UAV at (0, 0, 50), GUs at (30, 40) and (0, 0), even power and bandwidth:
  // rates 12.153286760760 and 19.889045671067 Mbit/s,
  // reward = mean - 0.5 std = 14.087226488337.
  EnvParams p;
  ChannelConsts k(p);
  double uav[3] = {0, 0, 50};
  double gus[4] = {30, 40, 0, 0};
  double work[8], rates[2];
  UavRatesResult r =
      UavRates(p, k, uav, gus, 2, AllocOption::kEven, AllocOption::kEven,
               nullptr, nullptr, work, rates);
  EXPECT_NEAR(rates[0], 12.153286760760173, 1e-9);
  EXPECT_NEAR(rates[1], 19.889045671066768, 1e-9);
  EXPECT_NEAR(r.reward, 14.087226488336823, 1e-9);
  EXPECT_NEAR(r.reward, StdRegularisedReward(rates, 2, 0.5), 1e-12);
}

// The rates take log2 from Log2Doubles (within 1 ulp of the exact value),
// not std::log2: each rate is within 3 ulps of the one computed with
// std::log2 (FastRateBps) from the same shares, for every option.
TEST(ChannelTest, UavRatesAreWithinThreeUlpsOfTheLibmRates) {
  EnvParams p;
  ChannelConsts k(p);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> xy(-100, 100), z(10, 100), u01(0, 1);
  double worst = 0;
  int differ = 0, total = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int s = 1 + trial % 16;
    const auto opt_p = static_cast<AllocOption>(1 + trial % 4);
    const auto opt_b = static_cast<AllocOption>(1 + (trial / 4) % 4);
    double uav[3] = {xy(rng), xy(rng), z(rng)};
    std::vector<double> gus(2 * s), up(s), ub(s), work(4 * s), rates(s);
    for (double& g : gus) g = xy(rng);
    for (int i = 0; i < s; ++i) {
      up[i] = u01(rng);
      ub[i] = u01(rng);
    }
    const UavRatesResult r =
        UavRates(p, k, uav, gus.data(), s, opt_p, opt_b, up.data(), ub.data(),
                 work.data(), rates.data());
    std::vector<double> d2(s), sp(s), sb(s), want(s);
    for (int i = 0; i < s; ++i) {
      const double dx = uav[0] - gus[2 * i], dy = uav[1] - gus[2 * i + 1];
      d2[i] = std::max(1e-4, dx * dx + dy * dy + uav[2] * uav[2]);
    }
    AllocateShares(opt_p, s, d2.data(), up.data(), p.alpha, p.c1, p.c2,
                   p.p_min_frac, sp.data());
    AllocateShares(opt_b, s, d2.data(), ub.data(), p.alpha, p.c1, p.c2,
                   p.b_min_Hz / p.B_total_Hz, sb.data());
    for (int i = 0; i < s; ++i) {
      want[i] = 1e-6 * FastRateBps(k, sp[i] * k.p_total_w, sb[i] * p.B_total_Hz,
                                   d2[i]);
      const double ulp = std::nextafter(want[i], INFINITY) - want[i];
      worst = std::max(worst, std::abs(rates[i] - want[i]) / ulp);
      differ += rates[i] != want[i];
      ++total;
    }
    EXPECT_NEAR(r.reward, StdRegularisedReward(want.data(), s, p.lambda),
                1e-12 * std::max(1.0, std::abs(r.reward)));
  }
  EXPECT_LE(worst, 3.0);
  EXPECT_LT(differ, total / 10) << differ << " of " << total;
}

TEST(ChannelTest, RewardIsMeanMinusLambdaPopulationStd) {
  double r[4] = {1.0, 2.0, 3.0, 6.0};
  // mean 3, population variance (4 + 1 + 0 + 9) / 4 = 3.5
  EXPECT_NEAR(StdRegularisedReward(r, 4, 0.5), 3.0 - 0.5 * std::sqrt(3.5),
              1e-12);
  EXPECT_NEAR(StdRegularisedReward(r, 4, 0.0), 3.0, 1e-12);
  double one = 7.0;
  EXPECT_EQ(StdRegularisedReward(&one, 1, 0.5), 7.0);
}

TEST(ChannelTest, EveryOptionSumsToBudgetAndRespectsMinimum) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ud(1e-6, 1.0);
  std::uniform_real_distribution<double> dd(10.0 * 10.0, 300.0 * 300.0);
  for (int trial = 0; trial < 5000; ++trial) {
    int s = 1 + static_cast<int>(rng() % 40);
    double min_share = (rng() % 4 == 0) ? 0.0 : ud(rng) * 0.1;
    double alpha = (rng() % 2) ? 2.0 : 0.5 + 3 * ud(rng);
    std::vector<double> d2(s), u(s), out(s);
    for (int i = 0; i < s; ++i) {
      d2[i] = dd(rng);
      u[i] = ud(rng);
    }
    for (int o = 1; o <= 4; ++o) {
      AllocateShares(static_cast<AllocOption>(o), s, d2.data(), u.data(), alpha,
                     0.5, 0.5, min_share, out.data());
      double sum = 0;
      for (int i = 0; i < s; ++i) {
        sum += out[i];
        if (min_share * s < 1.0) {
          EXPECT_GE(out[i], min_share * (1 - 1e-12)) << "option " << o;
        } else {
          EXPECT_NEAR(out[i], 1.0 / s, 1e-15);
        }
      }
      EXPECT_NEAR(sum, 1.0, 1e-12) << "option " << o << " s " << s;
    }
  }
}

TEST(ChannelTest, OptionsFollowTheirDefinitions) {
  double d2[3] = {100.0, 400.0, 2500.0};  // d = 10, 20, 50
  double u[3] = {0.2, 0.3, 0.5};
  double out[3];
  AllocateShares(AllocOption::kRandom, 3, d2, u, 2.0, 0.5, 0.5, 0.0, out);
  EXPECT_NEAR(out[0], 0.2, 1e-15);
  EXPECT_NEAR(out[2], 0.5, 1e-15);
  AllocateShares(AllocOption::kEven, 3, d2, u, 2.0, 0.5, 0.5, 0.0, out);
  EXPECT_NEAR(out[1], 1.0 / 3, 1e-15);
  // d^-2 = 0.01, 0.0025, 0.0004; sum 0.0129.
  AllocateShares(AllocOption::kDistance, 3, d2, u, 2.0, 0.5, 0.5, 0.0, out);
  EXPECT_NEAR(out[0], 0.01 / 0.0129, 1e-12);
  EXPECT_NEAR(out[2], 0.0004 / 0.0129, 1e-12);
  AllocateShares(AllocOption::kMixed, 3, d2, u, 2.0, 0.25, 0.75, 0.0, out);
  EXPECT_NEAR(out[1], 0.25 * 0.0025 / 0.0129 + 0.75 * 0.3, 1e-12);
  // alpha = 1: d^-1 = 0.1, 0.05, 0.02.
  AllocateShares(AllocOption::kDistance, 3, d2, u, 1.0, 0.5, 0.5, 0.0, out);
  EXPECT_NEAR(out[1], 0.05 / 0.17, 1e-12);
}

TEST(ChannelTest, MinimumRaisesSmallSharesAndScalesOthers) {
  // Shares 0.9, 0.06, 0.04 with minimum 0.1: the two small ones are pinned
  // to 0.1, the large one gets the remaining 0.8.
  double s[3] = {0.9, 0.06, 0.04};
  EnforceMinimum(3, 0.1, s);
  EXPECT_NEAR(s[0], 0.8, 1e-15);
  EXPECT_NEAR(s[1], 0.1, 1e-15);
  EXPECT_NEAR(s[2], 0.1, 1e-15);
  // Scaling can push another share below the minimum: it is pinned too.
  double t[3] = {0.85, 0.1, 0.05};
  EnforceMinimum(3, 0.12, t);
  EXPECT_NEAR(t[0], 0.76, 1e-12);
  EXPECT_NEAR(t[1], 0.12, 1e-15);
  EXPECT_NEAR(t[2], 0.12, 1e-15);
  // Minimums that exceed the budget: even split.
  double v[4] = {0.7, 0.1, 0.1, 0.1};
  EnforceMinimum(4, 0.3, v);
  for (double x : v) EXPECT_NEAR(x, 0.25, 1e-15);
}

}  // namespace
}  // namespace gamatr::env
