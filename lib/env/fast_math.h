// Elementwise functions of the env kernel, in plain arithmetic that
// the compiler widens in each clone of env/simd.h: every lane runs the
// scalar operations in the same order, and contraction is off, so every
// clone and every build computes the same bits.
// Thread safety: pure functions.
#ifndef GAMATR_ENV_FAST_MATH_H_
#define GAMATR_ENV_FAST_MATH_H_

namespace gamatr::env {

// v[i] = tanh(v[i]) for i < n, finite inputs. The rational approximation
// of Eigen 3.4's float tanh without FMA (inputs clamped to +-7.9053111,
// an odd degree-13 numerator over an even degree-6 denominator, the
// identity below |x| = 4e-4): the same bits as Eigen's ArrayXf::tanh in an
// SSE build (fast_math_test compares them), |error| < 5e-7 against the
// double tanh.
void TanhFloats(float* v, int n);

// v[i] = log2(v[i]) for i < n. For positive normal finite inputs: the
// exponent plus log2 of the mantissa m in [sqrt(1/2), sqrt(2)), from
// log(m) = f - f^2/2 + s (f^2/2 + R(s^2)), f = m - 1, s = f / (2 + f),
// with the degree-14 minimax R of the classic (fdlibm) log and a split of
// 1/ln 2 into head and tail, so the result is within 1 ulp of the exact
// value (fast_math_test checks it against the long double log2 and std::log2
// within 1 ulp). Other inputs (zero, negative, subnormal, inf, nan) take
// std::log2. The same bits for an element whatever n, its position or the
// clone.
void Log2Doubles(double* v, int n);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_FAST_MATH_H_
