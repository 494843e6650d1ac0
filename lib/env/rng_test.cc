#include "env/rng.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace gamatr::env {
namespace {

TEST(RngTest, PureFunctionOfSeedAndCounter) {
  Counter c{3, 4, 5, 6, Purpose::kGuMove, 0};
  auto a = Philox4x32(42, c);
  auto b = Philox4x32(42, c);
  EXPECT_EQ(a, b);
  EXPECT_NE(Philox4x32(43, c), a);
  for (int field = 0; field < 6; ++field) {
    Counter d = c;
    switch (field) {
      case 0:
        d.env++;
        break;
      case 1:
        d.episode++;
        break;
      case 2:
        d.step++;
        break;
      case 3:
        d.entity++;
        break;
      case 4:
        d.purpose = Purpose::kShares;
        break;
      case 5:
        d.block++;
        break;
    }
    EXPECT_NE(Philox4x32(42, d), a) << "field " << field;
  }
}

TEST(RngTest, MatchesPhiloxKnownAnswer) {
  // Random123's kat_vectors: philox4x32 10 rounds, counter and key all zero.
  Counter zero{0, 0, 0, 0, static_cast<Purpose>(0), 0};
  auto w = Philox4x32(0, zero);
  EXPECT_EQ(w[0], 0x6627e8d5u);
  EXPECT_EQ(w[1], 0xe169c58du);
  EXPECT_EQ(w[2], 0xbc57ac4cu);
  EXPECT_EQ(w[3], 0x9b00dbd8u);
}

TEST(RngTest, Uniforms4OverEntitiesAreThePhiloxWordsOfEachEntity) {
  // Every count around the blocks of 16, every entity against one scalar
  // Philox call: word k of entity i, as (w + 1/2) / 2^32.
  // On each code path this CPU has, and through the chosen one.
  const Counter c{7, 11, 13, 0, Purpose::kGuStep, 3};
  int paths = 0;
  for (int path = -1; path <= 2; ++path) {
    const auto p = static_cast<Uniforms4Path>(path < 0 ? 0 : path);
    if (!Uniforms4PathAvailable(p)) continue;
    ++paths;
    for (int count : {1, 2, 7, 8, 9, 15, 16, 17, 31, 32, 33, 40}) {
      std::vector<double> a(count), b(count), d(count), e(count);
      if (path < 0) {
        Uniforms4OverEntities(0x123456789abcdefULL, c, count, a.data(),
                              b.data(), d.data(), e.data());
      } else {
        Uniforms4OverEntitiesOn(p, 0x123456789abcdefULL, c, count, a.data(),
                                b.data(), d.data(), e.data());
      }
      for (int i = 0; i < count; ++i) {
        Counter ci = c;
        ci.entity = static_cast<uint32_t>(i);
        const auto w = Philox4x32(0x123456789abcdefULL, ci);
        const double* got[4] = {a.data(), b.data(), d.data(), e.data()};
        for (int k = 0; k < 4; ++k) {
          const double want = (w[k] + 0.5) * (1.0 / 4294967296.0);
          ASSERT_EQ(got[k][i], want) << "path " << path << " count " << count
                                     << " entity " << i << " word " << k;
        }
      }
    }
  }
  EXPECT_GE(paths, 2);  // the chosen one and the portable one at least
}

TEST(RngTest, UniformsAreInOpenIntervalWithMeanOneHalf) {
  double sum = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    Counter c{0, 0, static_cast<uint32_t>(i), 1, Purpose::kGuMove, 0};
    Uniform2 u = Uniforms(9, c);
    ASSERT_GT(u.a, 0.0);
    ASSERT_LT(u.a, 1.0);
    ASSERT_GT(u.b, 0.0);
    ASSERT_LT(u.b, 1.0);
    sum += u.a + u.b;
  }
  EXPECT_NEAR(sum / (2.0 * n), 0.5, 0.003);
}

TEST(RngTest, StreamWalksBlocksThenEntities) {
  Counter c{1, 2, 3, 0, Purpose::kOrder, 0};
  CounterStream s(5, c);
  std::set<double> seen;
  for (int i = 0; i < 2000; ++i) seen.insert(s.Next());
  EXPECT_EQ(seen.size(), 2000u);
  CounterStream s2(5, c);
  EXPECT_EQ(s2.Next(), Uniforms(5, c).a);
}

}  // namespace
}  // namespace gamatr::env
