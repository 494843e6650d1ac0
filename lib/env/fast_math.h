// Elementwise float functions of the observation, in plain arithmetic that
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

}  // namespace gamatr::env

#endif  // GAMATR_ENV_FAST_MATH_H_
