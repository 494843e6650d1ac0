#include "env/channel.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "env/fast_math.h"
#include "env/simd.h"

namespace gamatr::env {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

double PathLossDb(const EnvParams& p, double d) {
  return 20.0 * std::log10(4.0 * kPi * p.f_c * d / p.c) + p.eta_LoS_dB;
}

double ReceivedPowerW(const EnvParams& p, double p_w, double d) {
  double p_dbm = 10.0 * std::log10(p_w / 1e-3);
  double rx_dbm = p_dbm - PathLossDb(p, d);
  return 1e-3 * std::pow(10.0, rx_dbm / 10.0);
}

double RateBps(const EnvParams& p, double p_w, double b_hz, double d) {
  if (b_hz <= 0 || p_w <= 0) return 0.0;
  double prx = ReceivedPowerW(p, p_w, d);
  return b_hz * std::log2(1.0 + prx / (p.n0 * b_hz));
}

ChannelConsts::ChannelConsts(const EnvParams& p)
    : gain_d2(std::pow(p.c / (4.0 * kPi * p.f_c), 2) *
              std::pow(10.0, -p.eta_LoS_dB / 10.0)),
      n0(p.n0),
      p_total_w(p.PTotalW()) {}

double FastRateBps(const ChannelConsts& k, double p_w, double b_hz, double d2) {
  if (b_hz <= 0 || p_w <= 0) return 0.0;
  double prx = p_w * k.gain_d2 / d2;
  return b_hz * std::log2(1.0 + prx / (k.n0 * b_hz));
}

void EnforceMinimum(int s, double min_share, double* share) {
  if (s <= 0) return;
  if (min_share * s >= 1.0) {
    for (int i = 0; i < s; ++i) share[i] = 1.0 / s;
    return;
  }
  if (min_share <= 0) return;
  bool any_below = false;
  for (int i = 0; i < s; ++i) any_below |= share[i] < min_share;
  if (!any_below) return;
  // Water-filling: pin every share below the minimum to it, rescale the
  // others into what is left, repeat until no rescaled share falls below.
  // Each pass pins at least one more share, so at most s passes.
  constexpr int kMaxStack = 64;
  bool pinned_stack[kMaxStack];
  std::vector<bool> heap;  // only for more than kMaxStack shares
  if (s > kMaxStack) heap.assign(s, false);
  auto pinned_at = [&](int i) -> bool {
    return s > kMaxStack ? heap[i] : pinned_stack[i];
  };
  auto pin = [&](int i) {
    if (s > kMaxStack)
      heap[i] = true;
    else
      pinned_stack[i] = true;
  };
  for (int i = 0; i < std::min(s, kMaxStack); ++i) pinned_stack[i] = false;
  int num_pinned = 0;
  for (;;) {
    bool changed = false;
    for (int i = 0; i < s; ++i) {
      if (!pinned_at(i) && share[i] < min_share) {
        pin(i);
        ++num_pinned;
        changed = true;
      }
    }
    if (!changed) break;
    double free_sum = 0;
    for (int i = 0; i < s; ++i)
      if (!pinned_at(i)) free_sum += share[i];
    double left = 1.0 - num_pinned * min_share;
    for (int i = 0; i < s; ++i) {
      if (pinned_at(i)) {
        share[i] = min_share;
      } else {
        share[i] = free_sum > 0 ? share[i] * (left / free_sum)
                                : left / (s - num_pinned);
      }
    }
  }
}

GAMATR_ENV_CLONES void AllocateShares(AllocOption option, int s,
                                      const double* d2, const double* u,
                                      double alpha, double c1, double c2,
                                      double min_share, double* out) {
  if (s <= 0) return;
  auto distance_shares = [&](double* dst) {
    double sum = 0;
    for (int i = 0; i < s; ++i) {
      // d^-alpha = (d^2)^(-alpha/2); alpha = 2 is the default fast path.
      double w = alpha == 2.0 ? 1.0 / d2[i] : std::pow(d2[i], -0.5 * alpha);
      dst[i] = w;
      sum += w;
    }
    for (int i = 0; i < s; ++i) dst[i] /= sum;
  };
  auto random_shares = [&](double* dst) {
    double sum = 0;
    for (int i = 0; i < s; ++i) sum += u[i];
    for (int i = 0; i < s; ++i) dst[i] = u[i] / sum;
  };
  switch (option) {
    case AllocOption::kRandom:
      random_shares(out);
      break;
    case AllocOption::kEven:
      for (int i = 0; i < s; ++i) out[i] = 1.0 / s;
      break;
    case AllocOption::kDistance:
      distance_shares(out);
      break;
    case AllocOption::kMixed: {
      distance_shares(out);
      double usum = 0;
      for (int i = 0; i < s; ++i) usum += u[i];
      for (int i = 0; i < s; ++i) out[i] = c1 * out[i] + c2 * (u[i] / usum);
      break;
    }
  }
  EnforceMinimum(s, min_share, out);
}

MeanStd ComputeMeanStd(const double* v, int s) {
  double sum = 0;
  for (int i = 0; i < s; ++i) sum += v[i];
  double mean = sum / s;
  double var = 0;
  for (int i = 0; i < s; ++i) var += (v[i] - mean) * (v[i] - mean);
  return {mean, std::sqrt(var / s)};
}

double SystemReward(const double* mean, const double* std, const int* count,
                    int M, double lambda) {
  double n = 0, sum = 0;
  for (int m = 0; m < M; ++m) {
    n += count[m];
    sum += count[m] * mean[m];
  }
  if (n <= 0) return 0.0;
  const double mu = sum / n;
  double var = 0;
  for (int m = 0; m < M; ++m) {
    const double d = mean[m] - mu;
    var += count[m] * (std[m] * std[m] + d * d);
  }
  return mu - lambda * std::sqrt(var / n);
}

double StdRegularisedReward(const double* rates_mbps, int s, double lambda) {
  MeanStd ms = ComputeMeanStd(rates_mbps, s);
  return ms.mean - lambda * ms.std;
}

namespace {

// Shares of one option from the GUs' distance weights w (d^-alpha) and
// draws u, with the sums of both over the UAV's GUs: AllocateShares'
// expressions, term for term, before the minimum.
inline void OptionShares(AllocOption option, int s, const double* w,
                         const double* u, double sum_w, double sum_u, double c1,
                         double c2, double* out) {
  switch (option) {
    case AllocOption::kRandom:
      for (int i = 0; i < s; ++i) out[i] = u[i] / sum_u;
      break;
    case AllocOption::kEven:
      for (int i = 0; i < s; ++i) out[i] = 1.0 / s;
      break;
    case AllocOption::kDistance:
      for (int i = 0; i < s; ++i) out[i] = w[i] / sum_w;
      break;
    case AllocOption::kMixed:
      for (int i = 0; i < s; ++i)
        out[i] = c1 * (w[i] / sum_w) + c2 * (u[i] / sum_u);
      break;
  }
}

// EnforceMinimum, called only where it changes something.
inline void Minimum(int s, double min_share, double* share) {
  if (min_share * s >= 1.0) {
    EnforceMinimum(s, min_share, share);
    return;
  }
  if (min_share <= 0) return;
  bool any_below = false;
  for (int i = 0; i < s; ++i) any_below |= share[i] < min_share;
  if (any_below) EnforceMinimum(s, min_share, share);
}

inline bool UsesDistance(AllocOption o) {
  return o == AllocOption::kDistance || o == AllocOption::kMixed;
}
inline bool UsesDraws(AllocOption o) {
  return o == AllocOption::kRandom || o == AllocOption::kMixed;
}

}  // namespace

// AllocateShares twice, fused: the distances, the distance weights and
// the sums that both options need in one pass, each share in one more.
// Every value is the same expression in the same order as there (the sums
// run over i upwards), so the bits equal AllocateShares' (env_test's
// digests).
GAMATR_ENV_CLONES void UavShareParts(const EnvParams& p, const double* uav,
                                     const double* gu_xy, int s,
                                     AllocOption power, AllocOption bandwidth,
                                     const double* u_p, const double* u_b,
                                     double* d2, double* sp, double* sb) {
  if (s <= 0) return;
  const double ux = uav[0], uy = uav[1], dz = uav[2];
  if (s == 1) {
    // One GU (every UAV but the last in the paper's scenarios): the same
    // expressions without the loops.
    const double dx = ux - gu_xy[0], dy = uy - gu_xy[1];
    const double v = dx * dx + dy * dy + dz * dz;
    const double d = v < 1e-4 ? 1e-4 : v;
    d2[0] = d;
    double w = 0;
    if (UsesDistance(power) || UsesDistance(bandwidth)) {
      w = p.alpha == 2.0 ? 1.0 / d : std::pow(d, -0.5 * p.alpha);
    }
    const double sum_w = 0.0 + w;
    auto share = [&](AllocOption o, const double* u) {
      switch (o) {
        case AllocOption::kRandom:
          return u[0] / (0.0 + u[0]);
        case AllocOption::kEven:
          return 1.0 / 1;
        case AllocOption::kDistance:
          return w / sum_w;
        case AllocOption::kMixed:
          return p.c1 * (w / sum_w) + p.c2 * (u[0] / (0.0 + u[0]));
      }
      return 0.0;
    };
    sp[0] = share(power, u_p);
    sb[0] = share(bandwidth, u_b);
    Minimum(1, p.p_min_frac, sp);
    Minimum(1, p.b_min_Hz / p.B_total_Hz, sb);
    return;
  }
  for (int i = 0; i < s; ++i) {
    const double dx = ux - gu_xy[2 * i];
    const double dy = uy - gu_xy[2 * i + 1];
    const double v = dx * dx + dy * dy + dz * dz;
    d2[i] = v < 1e-4 ? 1e-4 : v;
  }
  double sum_w = 0, sum_up = 0, sum_ub = 0;
  // sb holds the distance weights until the bandwidth shares replace them.
  if (UsesDistance(power) || UsesDistance(bandwidth)) {
    // d^-alpha = (d^2)^(-alpha/2); alpha = 2 is the default fast path.
    if (p.alpha == 2.0) {
      for (int i = 0; i < s; ++i) sb[i] = 1.0 / d2[i];
    } else {
      for (int i = 0; i < s; ++i) sb[i] = std::pow(d2[i], -0.5 * p.alpha);
    }
    for (int i = 0; i < s; ++i) sum_w += sb[i];
  }
  if (UsesDraws(power)) {
    for (int i = 0; i < s; ++i) sum_up += u_p[i];
  }
  if (UsesDraws(bandwidth)) {
    for (int i = 0; i < s; ++i) sum_ub += u_b[i];
  }
  OptionShares(power, s, sb, u_p, sum_w, sum_up, p.c1, p.c2, sp);
  OptionShares(bandwidth, s, sb, u_b, sum_w, sum_ub, p.c1, p.c2, sb);
  Minimum(s, p.p_min_frac, sp);
  Minimum(s, p.b_min_Hz / p.B_total_Hz, sb);
}

GAMATR_ENV_CLONES void RateArgs(const EnvParams& p, const ChannelConsts& k,
                                int n, const double* d2, const double* sp,
                                const double* sb, double* b_hz, double* arg) {
  const double p_w = k.p_total_w, gain_d2 = k.gain_d2, n0 = k.n0;
  const double b_total = p.B_total_Hz;
  for (int i = 0; i < n; ++i) {
    // FastRateBps's terms, in its order, without a branch (so the loop is
    // widened): a GU without power or bandwidth gets b 0 and log2 argument 1.
    const double pw = sp[i] * p_w, b = sb[i] * b_total;
    const bool off = b <= 0 || pw <= 0;
    const double prx = pw * gain_d2 / d2[i];
    const double a = 1.0 + prx / (n0 * b);
    b_hz[i] = off ? 0.0 : b;
    arg[i] = off ? 1.0 : a;
  }
}

void UavRateParts(const EnvParams& p, const ChannelConsts& k, const double* uav,
                  const double* gu_xy, int s, AllocOption power,
                  AllocOption bandwidth, const double* u_p, const double* u_b,
                  double* work, double* b_hz, double* arg) {
  if (s <= 0) return;
  double* d2 = work;
  double* sp = work + s;
  double* sb = work + 2 * s;
  UavShareParts(p, uav, gu_xy, s, power, bandwidth, u_p, u_b, d2, sp, sb);
  RateArgs(p, k, s, d2, sp, sb, b_hz, arg);
}

UavRatesResult FinishRates(const EnvParams& p, int s, const double* b_hz,
                           const double* log2_arg, double* rates_mbps) {
  for (int i = 0; i < s; ++i) rates_mbps[i] = 1e-6 * (b_hz[i] * log2_arg[i]);
  if (s == 1) {
    // ComputeMeanStd of one finite value r: mean (0 + r) / 1 = r and std
    // sqrt((r - r)^2 / 1) = 0, so the reward is r - lambda * 0 = r.
    const double r = rates_mbps[0];
    return {r - p.lambda * 0.0, r, 0.0};
  }
  MeanStd ms = ComputeMeanStd(rates_mbps, s);
  return {ms.mean - p.lambda * ms.std, ms.mean, ms.std};
}

UavRatesResult UavRates(const EnvParams& p, const ChannelConsts& k,
                        const double* uav, const double* gu_xy, int s,
                        AllocOption power, AllocOption bandwidth,
                        const double* u_p, const double* u_b, double* work,
                        double* rates_mbps) {
  // The rates hold the log2 arguments until FinishRates.
  double* b_hz = work + 3 * s;
  UavRateParts(p, k, uav, gu_xy, s, power, bandwidth, u_p, u_b, work, b_hz,
               rates_mbps);
  Log2Doubles(rates_mbps, s);
  return FinishRates(p, s, b_hz, rates_mbps, rates_mbps);
}

}  // namespace gamatr::env
