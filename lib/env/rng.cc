#include "env/rng.h"

#include "env/simd.h"

#if defined(GAMATR_ENV_HAVE_CLONES)
#include <immintrin.h>
#endif

namespace gamatr::env {

namespace {

constexpr uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
constexpr uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
constexpr double kScale = 1.0 / 4294967296.0;

// Philox4x32-10 of entities base .. base + kLanes - 1 in plain C++, the
// first n of them stored: the path of CPUs without AVX2 and of builds
// without clones.
template <int kLanes>
inline void PhiloxLanes(uint64_t seed, const Counter& c, uint32_t tail,
                        int base, int n, double* a, double* b, double* d,
                        double* e) {
  uint32_t x0[kLanes], x1[kLanes], x2[kLanes], x3[kLanes];
  for (int l = 0; l < kLanes; ++l) {
    x0[l] = c.env;
    x1[l] = c.episode;
    x2[l] = c.step;
    x3[l] = (static_cast<uint32_t>(base + l) << 16) | tail;
  }
  uint32_t k0 = static_cast<uint32_t>(seed);
  uint32_t k1 = static_cast<uint32_t>(seed >> 32);
  for (int r = 0; r < 10; ++r) {
    for (int l = 0; l < kLanes; ++l) {
      uint64_t p0 = static_cast<uint64_t>(kM0) * x0[l];
      uint64_t p1 = static_cast<uint64_t>(kM1) * x2[l];
      uint32_t y0 = static_cast<uint32_t>(p1 >> 32) ^ x1[l] ^ k0;
      uint32_t y2 = static_cast<uint32_t>(p0 >> 32) ^ x3[l] ^ k1;
      x1[l] = static_cast<uint32_t>(p1);
      x3[l] = static_cast<uint32_t>(p0);
      x0[l] = y0;
      x2[l] = y2;
    }
    k0 += kW0;
    k1 += kW1;
  }
  for (int l = 0; l < n; ++l) {
    a[base + l] = (x0[l] + 0.5) * kScale;
    b[base + l] = (x1[l] + 0.5) * kScale;
    d[base + l] = (x2[l] + 0.5) * kScale;
    e[base + l] = (x3[l] + 0.5) * kScale;
  }
}

void Uniforms4Portable(uint64_t seed, Counter c, int count, double* a,
                       double* b, double* d, double* e) {
  const uint32_t tail = (static_cast<uint32_t>(c.purpose) << 8) | c.block;
  for (int base = 0; base < count; base += 16) {
    const int n = count - base < 16 ? count - base : 16;
    PhiloxLanes<16>(seed, c, tail, base, n, a, b, d, e);
  }
}

#if defined(GAMATR_ENV_HAVE_CLONES)

// The vector paths hold each 32-bit word in a 64-bit lane: a round's
// products are then one pmuludq per vector (it multiplies the low halves
// of the lanes, so the high halves may hold anything until the end), its
// high halves a shift, and no shuffles between 32- and 64-bit lanes are
// needed. A word w becomes the double w exactly as the mantissa of 2^52
// less 2^52, then (w + 0.5) * 2^-32 as in the portable path: the same bits.

// Every lane: the masked forms of the AVX-512 shifts and products (zeros
// where a lane is masked out) need no undefined pass-through operand, which
// GCC 12 warns about.
constexpr __mmask8 kAll = 0xFF;

// A word's low 32 bits w as (w + 0.5) * 2^-32.
__attribute__((target("avx512f"))) inline __m512d Unit512(__m512i w) {
  const __m512i low = _mm512_set1_epi64(0xFFFFFFFFu);
  const __m512i two52 = _mm512_set1_epi64(0x4330000000000000);
  const __m512d v = _mm512_sub_pd(
      _mm512_castsi512_pd(_mm512_or_si512(_mm512_and_si512(w, low), two52)),
      _mm512_set1_pd(4503599627370496.0));
  return _mm512_mul_pd(_mm512_add_pd(v, _mm512_set1_pd(0.5)),
                       _mm512_set1_pd(kScale));
}

__attribute__((target("avx2"))) inline __m256d Unit256(__m256i w) {
  const __m256i low = _mm256_set1_epi64x(0xFFFFFFFFu);
  const __m256i two52 = _mm256_set1_epi64x(0x4330000000000000);
  const __m256d v = _mm256_sub_pd(
      _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(w, low), two52)),
      _mm256_set1_pd(4503599627370496.0));
  return _mm256_mul_pd(_mm256_add_pd(v, _mm256_set1_pd(0.5)),
                       _mm256_set1_pd(kScale));
}

// 16 entities per block in 2 x 8 lanes.
__attribute__((target("avx512f"))) void Uniforms4Avx512(uint64_t seed,
                                                        Counter c, int count,
                                                        double* a, double* b,
                                                        double* d, double* e) {
  const uint32_t tail = (static_cast<uint32_t>(c.purpose) << 8) | c.block;
  const __m512i m0 = _mm512_set1_epi64(kM0), m1 = _mm512_set1_epi64(kM1);
  const __m512i low = _mm512_set1_epi64(0xFFFFFFFFu);
  const __m512i iota = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  for (int base = 0; base < count; base += 16) {
    __m512i x0[2], x1[2], x2[2], x3[2];
    for (int h = 0; h < 2; ++h) {
      x0[h] = _mm512_set1_epi64(c.env);
      x1[h] = _mm512_set1_epi64(c.episode);
      x2[h] = _mm512_set1_epi64(c.step);
      const __m512i ent =
          _mm512_add_epi64(iota, _mm512_set1_epi64(base + 8 * h));
      x3[h] = _mm512_and_si512(
          _mm512_or_si512(_mm512_maskz_slli_epi64(kAll, ent, 16),
                          _mm512_set1_epi64(tail)),
          low);
    }
    uint32_t k0 = static_cast<uint32_t>(seed);
    uint32_t k1 = static_cast<uint32_t>(seed >> 32);
    for (int r = 0; r < 10; ++r) {
      const __m512i vk0 = _mm512_set1_epi64(k0), vk1 = _mm512_set1_epi64(k1);
      for (int h = 0; h < 2; ++h) {
        const __m512i p0 = _mm512_maskz_mul_epu32(kAll, x0[h], m0);
        const __m512i p1 = _mm512_maskz_mul_epu32(kAll, x2[h], m1);
        x0[h] = _mm512_xor_si512(
            _mm512_xor_si512(_mm512_maskz_srli_epi64(kAll, p1, 32), x1[h]),
            vk0);
        x2[h] = _mm512_xor_si512(
            _mm512_xor_si512(_mm512_maskz_srli_epi64(kAll, p0, 32), x3[h]),
            vk1);
        x1[h] = p1;
        x3[h] = p0;
      }
      k0 += kW0;
      k1 += kW1;
    }
    const int n = count - base < 16 ? count - base : 16;
    double out[4][16];
    double* dst[4] = {a + base, b + base, d + base, e + base};
    const __m512i* words[4] = {x0, x1, x2, x3};
    for (int k = 0; k < 4; ++k) {
      if (n == 16) {
        _mm512_storeu_pd(dst[k], Unit512(words[k][0]));
        _mm512_storeu_pd(dst[k] + 8, Unit512(words[k][1]));
      } else {
        _mm512_storeu_pd(out[k], Unit512(words[k][0]));
        _mm512_storeu_pd(out[k] + 8, Unit512(words[k][1]));
        for (int l = 0; l < n; ++l) dst[k][l] = out[k][l];
      }
    }
  }
}

// 8 entities per block in 2 x 4 lanes.
__attribute__((target("avx2"))) void Uniforms4Avx2(uint64_t seed, Counter c,
                                                   int count, double* a,
                                                   double* b, double* d,
                                                   double* e) {
  const uint32_t tail = (static_cast<uint32_t>(c.purpose) << 8) | c.block;
  const __m256i m0 = _mm256_set1_epi64x(kM0), m1 = _mm256_set1_epi64x(kM1);
  const __m256i low = _mm256_set1_epi64x(0xFFFFFFFFu);
  const __m256i iota = _mm256_set_epi64x(3, 2, 1, 0);
  for (int base = 0; base < count; base += 8) {
    __m256i x0[2], x1[2], x2[2], x3[2];
    for (int h = 0; h < 2; ++h) {
      x0[h] = _mm256_set1_epi64x(c.env);
      x1[h] = _mm256_set1_epi64x(c.episode);
      x2[h] = _mm256_set1_epi64x(c.step);
      const __m256i ent =
          _mm256_add_epi64(iota, _mm256_set1_epi64x(base + 4 * h));
      x3[h] = _mm256_and_si256(
          _mm256_or_si256(_mm256_slli_epi64(ent, 16), _mm256_set1_epi64x(tail)),
          low);
    }
    uint32_t k0 = static_cast<uint32_t>(seed);
    uint32_t k1 = static_cast<uint32_t>(seed >> 32);
    for (int r = 0; r < 10; ++r) {
      const __m256i vk0 = _mm256_set1_epi64x(k0), vk1 = _mm256_set1_epi64x(k1);
      for (int h = 0; h < 2; ++h) {
        const __m256i p0 = _mm256_mul_epu32(x0[h], m0);
        const __m256i p1 = _mm256_mul_epu32(x2[h], m1);
        x0[h] = _mm256_xor_si256(
            _mm256_xor_si256(_mm256_srli_epi64(p1, 32), x1[h]), vk0);
        x2[h] = _mm256_xor_si256(
            _mm256_xor_si256(_mm256_srli_epi64(p0, 32), x3[h]), vk1);
        x1[h] = p1;
        x3[h] = p0;
      }
      k0 += kW0;
      k1 += kW1;
    }
    const int n = count - base < 8 ? count - base : 8;
    double out[4][8];
    double* dst[4] = {a + base, b + base, d + base, e + base};
    const __m256i* words[4] = {x0, x1, x2, x3};
    for (int k = 0; k < 4; ++k) {
      if (n == 8) {
        _mm256_storeu_pd(dst[k], Unit256(words[k][0]));
        _mm256_storeu_pd(dst[k] + 4, Unit256(words[k][1]));
      } else {
        _mm256_storeu_pd(out[k], Unit256(words[k][0]));
        _mm256_storeu_pd(out[k] + 4, Unit256(words[k][1]));
        for (int l = 0; l < n; ++l) dst[k][l] = out[k][l];
      }
    }
  }
}

#endif  // GAMATR_ENV_HAVE_CLONES

using Uniforms4Fn = void (*)(uint64_t, Counter, int, double*, double*, double*,
                             double*);

Uniforms4Fn PathFn(Uniforms4Path path) {
  switch (path) {
#if defined(GAMATR_ENV_HAVE_CLONES)
    case Uniforms4Path::kAvx512:
      return Uniforms4Avx512;
    case Uniforms4Path::kAvx2:
      return Uniforms4Avx2;
#endif
    default:
      return Uniforms4Portable;
  }
}

}  // namespace

bool Uniforms4PathAvailable(Uniforms4Path path) {
#if defined(GAMATR_ENV_HAVE_CLONES)
  __builtin_cpu_init();
#endif
  switch (path) {
    case Uniforms4Path::kPortable:
      return true;
#if defined(GAMATR_ENV_HAVE_CLONES)
    case Uniforms4Path::kAvx512:
      return __builtin_cpu_supports("avx512f");
    case Uniforms4Path::kAvx2:
      return __builtin_cpu_supports("avx2");
#endif
    default:
      return false;
  }
}

Uniforms4Path Uniforms4BestPath() {
  if (Uniforms4PathAvailable(Uniforms4Path::kAvx512)) {
    return Uniforms4Path::kAvx512;
  }
  if (Uniforms4PathAvailable(Uniforms4Path::kAvx2)) return Uniforms4Path::kAvx2;
  return Uniforms4Path::kPortable;
}

void Uniforms4OverEntitiesOn(Uniforms4Path path, uint64_t seed, Counter c,
                             int count, double* a, double* b, double* d,
                             double* e) {
  PathFn(path)(seed, c, count, a, b, d, e);
}

// Integer-only: the same bits on every machine and compiler, on each path.
void Uniforms4OverEntities(uint64_t seed, Counter c, int count, double* a,
                           double* b, double* d, double* e) {
  static const Uniforms4Fn fn = PathFn(Uniforms4BestPath());
  fn(seed, c, count, a, b, d, e);
}

}  // namespace gamatr::env
