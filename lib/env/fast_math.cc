#include "env/fast_math.h"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "env/simd.h"

namespace gamatr::env {

GAMATR_ENV_CLONES void TanhFloats(float* v, int n) {
  constexpr float kClamp = 7.90531110763549805f;
  constexpr float kTiny = 0.0004f;
  constexpr float a1 = 4.89352455891786e-03f, a3 = 6.37261928875436e-04f,
                  a5 = 1.48572235717979e-05f, a7 = 5.12229709037114e-08f,
                  a9 = -8.60467152213735e-11f, a11 = 2.00018790482477e-13f,
                  a13 = -2.76076847742355e-16f;
  constexpr float b0 = 4.89352518554385e-03f, b2 = 2.26843463243900e-03f,
                  b4 = 1.18534705686654e-04f, b6 = 1.19825839466702e-06f;
  for (int i = 0; i < n; ++i) {
    const float a = v[i];
    float x = a < kClamp ? a : kClamp;
    x = x > -kClamp ? x : -kClamp;
    const float x2 = x * x;
    float p = x2 * a13 + a11;
    p = x2 * p + a9;
    p = x2 * p + a7;
    p = x2 * p + a5;
    p = x2 * p + a3;
    p = x2 * p + a1;
    p = x * p;
    float q = x2 * b6 + b4;
    q = x2 * q + b2;
    q = x2 * q + b0;
    const float r = p / q;
    const float abs_a = a < 0 ? -a : a;
    v[i] = abs_a < kTiny ? x : r;
  }
}

namespace {

inline uint64_t Bits(double x) {
  uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
inline double FromBits(uint64_t u) {
  double x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

// log2(x) for a positive normal finite x.
inline double Log2Normal(double x) {
  // R(z) = z (Lg1 + z (Lg2 + ...)), as fdlibm's log (k_log.h).
  constexpr double Lg1 = 0x1.5555555555593p-1, Lg2 = 0x1.999999997fa04p-2,
                   Lg3 = 0x1.2492494229359p-2, Lg4 = 0x1.c71c51d8e78afp-3,
                   Lg5 = 0x1.7466496cb03dep-3, Lg6 = 0x1.39a09d078c69fp-3,
                   Lg7 = 0x1.2f112df3e5244p-3;
  // 1 / ln 2 = kInvLn2Hi + kInvLn2Lo, the head with 32 significant bits,
  // so hi * kInvLn2Hi below is exact (hi has 21).
  constexpr double kInvLn2Hi = 0x1.71547652p+0, kInvLn2Lo = 0x1.705fc2eefa2p-33;
  constexpr uint64_t kSqrtHalf = 0x3fe6a09e667f3bcdull;  // bits of sqrt(1/2)
  constexpr uint64_t kOne = 0x3ff0000000000000ull;
  constexpr uint64_t kMantissa = 0x000fffffffffffffull;
  constexpr uint64_t kTwo52 = 0x4330000000000000ull;  // bits of 2^52
  // x = 2^k m with m in [sqrt(1/2), sqrt(2)): the offset moves the
  // exponent's boundary from 1 to sqrt(1/2).
  const uint64_t u = Bits(x) + (kOne - kSqrtHalf);
  const uint64_t biased = u >> 52;  // k + 1023, in [0, 2047]
  const double k = (FromBits(kTwo52 | biased) - 0x1p52) - 1023.0;
  const double m = FromBits((u & kMantissa) + kSqrtHalf);
  const double f = m - 1.0;
  const double hfsq = 0.5 * f * f;
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double w = z * z;
  const double t1 = w * (Lg2 + w * (Lg4 + w * Lg6));
  const double t2 = z * (Lg1 + w * (Lg3 + w * (Lg5 + w * Lg7)));
  const double r = t2 + t1;
  // log(m) = hi + lo, hi with its low 32 bits cleared.
  const double hi = FromBits(Bits(f - hfsq) & 0xffffffff00000000ull);
  const double lo = f - hi - hfsq + s * (hfsq + r);
  double val_hi = hi * kInvLn2Hi;
  double val_lo = (lo + hi) * kInvLn2Lo + lo * kInvLn2Hi;
  // k + val_hi + val_lo, the first sum's rounding error carried.
  const double sum = k + val_hi;
  val_lo += (k - sum) + val_hi;
  val_hi = sum;
  return val_lo + val_hi;
}

}  // namespace

GAMATR_ENV_CLONES void Log2Doubles(double* v, int n) {
  bool all_normal = true;
  for (int i = 0; i < n; ++i)
    all_normal &= (v[i] >= DBL_MIN) & (v[i] <= DBL_MAX);
  if (all_normal) {
    for (int i = 0; i < n; ++i) v[i] = Log2Normal(v[i]);
    return;
  }
  for (int i = 0; i < n; ++i) {
    const double x = v[i];
    v[i] = x >= DBL_MIN && x <= DBL_MAX ? Log2Normal(x) : std::log2(x);
  }
}

}  // namespace gamatr::env
