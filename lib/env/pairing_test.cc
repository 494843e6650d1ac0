#include "env/pairing.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace gamatr::env {
namespace {

TEST(PairingTest, FirstOfTwoLeavesOne) {
  std::vector<uint8_t> taken(5, 0), allowed(5);
  PairingMask m;
  m.allowed = allowed.data();
  ASSERT_TRUE(ComputePairingMask(taken.data(), 5, 0, 2, &m).ok());
  EXPECT_EQ(m.min_count, 1);
  EXPECT_EQ(m.max_count, 4);
  EXPECT_FALSE(m.must_take_all());
}

TEST(PairingTest, LastTakesAllFree) {
  std::vector<uint8_t> taken = {1, 0, 1, 0, 0}, allowed(5);
  PairingMask m;
  m.allowed = allowed.data();
  ASSERT_TRUE(ComputePairingMask(taken.data(), 5, 1, 2, &m).ok());
  EXPECT_EQ(m.min_count, 3);
  EXPECT_EQ(m.max_count, 3);
  EXPECT_TRUE(m.must_take_all());
  EXPECT_EQ(allowed, (std::vector<uint8_t>{0, 1, 0, 1, 1}));
  std::vector<uint8_t> pick = {0, 1, 0, 1, 0};
  EXPECT_FALSE(CheckPairing(pick.data(), 5, m).ok());
  pick[4] = 1;
  EXPECT_TRUE(CheckPairing(pick.data(), 5, m).ok());
  pick[0] = 1;
  EXPECT_FALSE(CheckPairing(pick.data(), 5, m).ok());
}

TEST(PairingTest, InfeasibleStateIsAnError) {
  std::vector<uint8_t> taken = {1, 1, 1, 0}, allowed(4);
  PairingMask m;
  m.allowed = allowed.data();
  EXPECT_FALSE(ComputePairingMask(taken.data(), 4, 1, 4, &m).ok());
}

// Property: over random M, N and random feasible choices, following the
// masks always ends with every GU served exactly once and every agent
// serving at least one; the mask never admits a choice that would strand a
// later agent.
TEST(PairingTest, MasksKeepBothConstraintsForEveryPosition) {
  std::mt19937_64 rng(123);
  int checked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    int M = 1 + static_cast<int>(rng() % 8);
    int N = M + static_cast<int>(rng() % 12);
    std::vector<uint8_t> taken(N, 0), allowed(N), pick(N);
    std::vector<int> owner(N, -1);
    for (int k = 0; k < M; ++k) {
      PairingMask m;
      m.allowed = allowed.data();
      ASSERT_TRUE(ComputePairingMask(taken.data(), N, k, M, &m).ok());
      int free = 0;
      for (int n = 0; n < N; ++n) {
        EXPECT_EQ(allowed[n], taken[n] ? 0 : 1);
        free += allowed[n];
      }
      EXPECT_EQ(m.num_free, free);
      EXPECT_GE(m.min_count, 1);
      EXPECT_LE(m.min_count, m.max_count);
      // Taking the most allowed still leaves one GU per later agent.
      EXPECT_EQ(free - m.max_count, k == M - 1 ? 0 : M - 1 - k);
      if (k == M - 1) {
        EXPECT_EQ(m.min_count, free);
      }
      // A random choice of a random allowed size.
      int count = m.min_count +
                  static_cast<int>(rng() % (m.max_count - m.min_count + 1));
      std::vector<int> idx;
      for (int n = 0; n < N; ++n)
        if (allowed[n]) idx.push_back(n);
      std::shuffle(idx.begin(), idx.end(), rng);
      std::fill(pick.begin(), pick.end(), 0);
      for (int i = 0; i < count; ++i) pick[idx[i]] = 1;
      ASSERT_TRUE(CheckPairing(pick.data(), N, m).ok());
      // One too many (if possible) or a taken GU must be refused.
      if (count < free) {
        pick[idx[count]] = 1;
        EXPECT_EQ(CheckPairing(pick.data(), N, m).ok(),
                  count + 1 <= m.max_count);
        pick[idx[count]] = 0;
      }
      for (int n = 0; n < N; ++n) {
        if (pick[n]) {
          EXPECT_EQ(owner[n], -1);
          owner[n] = k;
          taken[n] = 1;
        }
      }
      ++checked;
    }
    for (int n = 0; n < N; ++n) EXPECT_NE(owner[n], -1);
    std::vector<int> served(M, 0);
    for (int n = 0; n < N; ++n) served[owner[n]]++;
    for (int k = 0; k < M; ++k) EXPECT_GE(served[k], 1);
  }
  EXPECT_GT(checked, 50000);
}

}  // namespace
}  // namespace gamatr::env
