#include "env/fast_math.h"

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

}  // namespace gamatr::env
