#include "env/rng.h"

#include "env/simd.h"

namespace gamatr::env {

namespace {

// Philox4x32-10 of entities base .. base + kLanes - 1, the first n of them
// stored. Always inlined, so it is compiled for the clone that calls it.
template <int kLanes>
__attribute__((always_inline)) inline void PhiloxLanes(
    uint64_t seed, const Counter& c, uint32_t tail, int base, int n, double* a,
    double* b, double* d, double* e) {
  constexpr uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  constexpr double kScale = 1.0 / 4294967296.0;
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

}  // namespace

// Integer-only: the same bits on every machine and compiler, and in each
// clone: AVX2 where the CPU has it, else the x86-64 baseline. Blocks of 16
// entities, the last one stored in part: under callgrind a block of 8 took
// 1.5 x the instructions of a block of 16 (paper-2x8's 8 GUs).
GAMATR_ENV_CLONES void Uniforms4OverEntities(uint64_t seed, Counter c,
                                             int count, double* a, double* b,
                                             double* d, double* e) {
  const uint32_t tail = (static_cast<uint32_t>(c.purpose) << 8) | c.block;
  for (int base = 0; base < count; base += 16) {
    const int n = count - base < 16 ? count - base : 16;
    PhiloxLanes<16>(seed, c, tail, base, n, a, b, d, e);
  }
}

}  // namespace gamatr::env
