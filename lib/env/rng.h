// Counter-based random numbers: every draw is a pure function of
// (run seed, env id, episode, step, entity, purpose, block).
//
// The generator is Philox4x32-10 (Salmon et al., "Parallel random numbers:
// as easy as 1, 2, 3", SC'11). The 64-bit seed is the key; the 128-bit counter
// packs (env id, episode, step, entity << 16 | purpose << 8 | block). One call
// yields four 32-bit words, i.e. two uniform doubles. Because no state is
// carried between draws, processes that hold different parts of the world
// agree on every shared draw without talking.
// Thread safety: all functions are pure.
#ifndef GAMATR_ENV_RNG_H_
#define GAMATR_ENV_RNG_H_

#include <array>
#include <cstdint>

namespace gamatr::env {

// What a draw is for. Values are part of the reproducibility contract:
// never renumber, only append.
enum class Purpose : uint8_t {
  kUavInit = 1,    // entity = UAV; block 0: x, y; block 1: z
  kGuInit = 2,     // entity = GU; x, y
  kGuMove = 3,     // unused: superseded by kGuStep (kept for the numbering)
  kOrder = 4,      // entity = 0; blocks: keys of the pairing permutation
  kShares = 5,     // unused: superseded by kGuStep (kept for the numbering)
  kPolicy = 6,     // entity = agent; draws of the built-in policies
  kLearner = 7,    // entity = agent; draws of learned policies' sampling
  kGuStep = 8,     // entity = GU; speed, heading, power share, bandwidth share
                   // (four 32-bit uniforms of one call)
  kMinibatch = 9,  // env = reserved, episode = update, step = epoch: the
                   // learner's shuffle of a batch into minibatches
};

struct Counter {
  uint32_t env = 0;
  uint32_t episode = 0;
  uint32_t step = 0;
  uint32_t entity = 0;  // < 65536
  Purpose purpose = Purpose::kUavInit;
  uint8_t block = 0;
};

inline std::array<uint32_t, 4> Philox4x32(uint64_t seed, const Counter& c) {
  constexpr uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  uint32_t x0 = c.env, x1 = c.episode, x2 = c.step;
  uint32_t x3 =
      (c.entity << 16) | (static_cast<uint32_t>(c.purpose) << 8) | c.block;
  uint32_t k0 = static_cast<uint32_t>(seed);
  uint32_t k1 = static_cast<uint32_t>(seed >> 32);
  for (int r = 0; r < 10; ++r) {
    uint64_t p0 = static_cast<uint64_t>(kM0) * x0;
    uint64_t p1 = static_cast<uint64_t>(kM1) * x2;
    uint32_t hi0 = static_cast<uint32_t>(p0 >> 32),
             lo0 = static_cast<uint32_t>(p0);
    uint32_t hi1 = static_cast<uint32_t>(p1 >> 32),
             lo1 = static_cast<uint32_t>(p1);
    uint32_t y0 = hi1 ^ x1 ^ k0;
    uint32_t y1 = lo1;
    uint32_t y2 = hi0 ^ x3 ^ k1;
    uint32_t y3 = lo0;
    x0 = y0;
    x1 = y1;
    x2 = y2;
    x3 = y3;
    k0 += kW0;
    k1 += kW1;
  }
  return {x0, x1, x2, x3};
}

// Maps 64 random bits to a double in the open interval (0, 1).
inline double ToUnitOpen(uint32_t hi, uint32_t lo) {
  uint64_t bits = (static_cast<uint64_t>(hi) << 32 | lo) >> 11;  // 53 bits
  return (static_cast<double>(bits) + 0.5) * (1.0 / 9007199254740992.0);
}

struct Uniform2 {
  double a;
  double b;
};

// Two independent U(0,1) draws (open interval) for one counter.
inline Uniform2 Uniforms(uint64_t seed, const Counter& c) {
  auto w = Philox4x32(seed, c);
  return {ToUnitOpen(w[0], w[1]), ToUnitOpen(w[2], w[3])};
}

// Four 32-bit-resolution U(0,1) draws per entity 0..count-1 of one counter
// (c.entity ignored), from one Philox call each: out[k][i] for k < 4.
void Uniforms4OverEntities(uint64_t seed, Counter c, int count, double* a,
                           double* b, double* d, double* e);

// The code paths of Uniforms4OverEntities, which computes the same bits on
// each: AVX-512F (blocks of 16 entities), AVX2 (blocks of 8), portable C++.
// Uniforms4OverEntities takes the best one the CPU has, chosen once; the
// vector paths exist in x86-64 builds without sanitizers (env/simd.h).
enum class Uniforms4Path { kPortable, kAvx2, kAvx512 };
bool Uniforms4PathAvailable(Uniforms4Path path);
Uniforms4Path Uniforms4BestPath();
// Uniforms4OverEntities on one path, which must be available (tests).
void Uniforms4OverEntitiesOn(Uniforms4Path path, uint64_t seed, Counter c,
                             int count, double* a, double* b, double* d,
                             double* e);

// A sequential stream of draws for one (seed, env, episode, step, purpose),
// for callers that need many draws for one purpose (e.g. a random
// permutation). It walks the block field, then the entity field: 2^25 draws
// before it repeats, so the caller must reserve the whole entity range of
// that purpose for the stream.
class CounterStream {
 public:
  CounterStream(uint64_t seed, Counter c) : seed_(seed), c_(c) {}
  double Next() {
    if (have_ == 0) {
      Uniform2 u = Uniforms(seed_, c_);
      spare_ = u.b;
      have_ = 1;
      c_.block = static_cast<uint8_t>(c_.block + 1);
      if (c_.block == 0) c_.entity = (c_.entity + 1) & 0xFFFFu;
      return u.a;
    }
    have_ = 0;
    return spare_;
  }

 private:
  uint64_t seed_;
  Counter c_;
  double spare_ = 0;
  int have_ = 0;
};

}  // namespace gamatr::env

#endif  // GAMATR_ENV_RNG_H_
