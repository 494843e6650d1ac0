// The air-to-ground channel and resource allocation of SPEC section 1:
// LoS path loss, Shannon rate, the four allocation options with minimums,
// and the std-regularised reward.
// Thread safety: all functions are pure.
#ifndef GAMATR_ENV_CHANNEL_H_
#define GAMATR_ENV_CHANNEL_H_

#include "env/params.h"

namespace gamatr::env {

// Allocation options, numbered as in the paper.
enum class AllocOption : int {
  kRandom = 1,
  kEven = 2,
  kDistance = 3,
  kMixed = 4
};
constexpr int kNumAllocOptions = 4;

// PL_dB = 20 log10(4 pi f_c d / c) + eta_LoS_dB, d in metres.
double PathLossDb(const EnvParams& p, double d);

// Received power in watts for transmit power `p_w` at distance `d`.
double ReceivedPowerW(const EnvParams& p, double p_w, double d);

// rate = B log2(1 + Prx / (n0 B)), bit/s. Zero when b_hz <= 0.
double RateBps(const EnvParams& p, double p_w, double b_hz, double d);

// Precomputed constants for the hot path: Prx = p_w * gain_over_d2 / d^2.
struct ChannelConsts {
  explicit ChannelConsts(const EnvParams& p);
  double gain_d2;  // (c / (4 pi f_c))^2 * 10^(-eta/10)
  double n0;
  double p_total_w;  // P_total in watts
};

// Rate in bit/s with precomputed constants; `d2` is the squared distance.
double FastRateBps(const ChannelConsts& k, double p_w, double b_hz, double d2);

// Shares for `s` GUs (s >= 1) of one UAV under `option`: out[i] >= 0 and
// sum(out) == 1 up to rounding. `d2` are squared distances (options 3, 4),
// `u` the U(0,1) draws (options 1, 4); either may be null if unused.
// `min_share` is the minimum fraction per GU (b_min / B_total or p_min_frac);
// shares below it are raised to it and the rest scaled down so the total
// stays 1; if s * min_share >= 1 the budget is split evenly.
void AllocateShares(AllocOption option, int s, const double* d2,
                    const double* u, double alpha, double c1, double c2,
                    double min_share, double* out);

// Enforces the minimum on shares that already sum to 1 (in place).
void EnforceMinimum(int s, double min_share, double* share);

// r = mean(rates) - lambda * std(rates) (population std), rates in Mbit/s.
double StdRegularisedReward(const double* rates_mbps, int s, double lambda);

// Rates in Mbit/s of the s GUs paired with one UAV at `uav` (x, y, z), the
// GUs at `gu_xy` (s pairs of x, y; z = 0), under the given options. `u_p`,
// `u_b` are the U(0,1) draws of options 1 and 4 (may be null otherwise).
// `work` must hold 4 * s doubles. Distances below 1 cm are taken as 1 cm.
// Returns the std-regularised reward of the UAV. The rates are those of
// UavRateParts, Log2Doubles (env/fast_math.h) and FinishRates: the env's
// step, which takes the log2 of all UAVs' GUs in one call, gives the same
// bits.
struct UavRatesResult {
  double reward;
  double mean_mbps;
  double std_mbps;
};
UavRatesResult UavRates(const EnvParams& p, const ChannelConsts& k,
                        const double* uav, const double* gu_xy, int s,
                        AllocOption power, AllocOption bandwidth,
                        const double* u_p, const double* u_b, double* work,
                        double* rates_mbps);

// UavRates in parts. UavRateParts writes, for each of the s GUs, its
// bandwidth b_hz[i] (0 where its power or bandwidth share is 0) and the
// argument of the Shannon rate's log2, arg[i] = 1 + Prx / (n0 b) (1 where
// b_hz[i] is 0). After arg is replaced by its log2, FinishRates gives
// rates_mbps[i] = 1e-6 b_hz[i] log2(arg[i]) and the UAV's reward.
// UavRateParts' `work` must hold 3 * s doubles.
void UavRateParts(const EnvParams& p, const ChannelConsts& k, const double* uav,
                  const double* gu_xy, int s, AllocOption power,
                  AllocOption bandwidth, const double* u_p, const double* u_b,
                  double* work, double* b_hz, double* arg);
// UavRateParts in two steps, so the second can run over the GUs of several
// UAVs at once: UavShareParts writes each GU's squared distance d2[i] and
// its power and bandwidth shares sp[i], sb[i]; RateArgs turns n GUs' d2,
// sp, sb into b_hz and arg as UavRateParts does. UavRateParts is the two
// one after the other, with d2, sp, sb in `work`.
void UavShareParts(const EnvParams& p, const double* uav, const double* gu_xy,
                   int s, AllocOption power, AllocOption bandwidth,
                   const double* u_p, const double* u_b, double* d2, double* sp,
                   double* sb);
void RateArgs(const EnvParams& p, const ChannelConsts& k, int n,
              const double* d2, const double* sp, const double* sb,
              double* b_hz, double* arg);
UavRatesResult FinishRates(const EnvParams& p, int s, const double* b_hz,
                           const double* log2_arg, double* rates_mbps);

// Population mean and standard deviation of s >= 1 values.
struct MeanStd {
  double mean;
  double std;
};
MeanStd ComputeMeanStd(const double* v, int s);

// The system reward (params.reward = system) of one step from each UAV's
// part: count[m] GUs with mean[m] and population std[m] of their rates.
// The pooled mean mu = sum_m count_m mean_m / N and variance
// sum_m count_m (std_m^2 + (mean_m - mu)^2) / N, N = sum_m count_m, give
// mu - lambda * sqrt(variance): mean minus lambda times std over all GUs.
double SystemReward(const double* mean, const double* std, const int* count,
                    int M, double lambda);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_CHANNEL_H_
