#include "runtime/trajectory.h"

#include <gtest/gtest.h>

#include <random>

namespace gamatr::runtime {
namespace {

// A chunk of one agent with every array filled from `seed`.
rl::RolloutBatch RandomChunk(int T, int K, int N, int D, uint32_t seed) {
  rl::RolloutBatch c;
  c.Resize(T, K, 1, N, D);
  std::mt19937 g(seed);
  std::uniform_real_distribution<float> u(-5, 5);
  for (float& x : c.obs) x = u(g);
  for (float& x : c.vel) x = u(g);
  for (auto& x : c.pairing) x = g() % 2;
  for (auto& x : c.allowed) x = g() % 2;
  for (auto& x : c.count_lo) x = static_cast<int16_t>(g() % 700) - 350;
  for (auto& x : c.count_hi) x = static_cast<int16_t>(g() % 30000);
  for (auto& x : c.power) x = static_cast<int8_t>(g() % 4);
  for (auto& x : c.bandwidth) x = static_cast<int8_t>(g() % 4);
  for (float& x : c.logp) x = u(g);
  for (float& x : c.reward) x = u(g);
  for (float& x : c.mean_rate) x = u(g);
  for (float& x : c.std_rate) x = u(g);
  return c;
}

SegmentMeta Meta(uint32_t agent, int step_begin, bool final, int K) {
  SegmentMeta m;
  m.run = "r";
  m.worker = 3;
  m.agent = agent;
  m.policy_version = 7;
  m.iteration = 9;
  m.episode = 2;
  m.start_id = 0xABCDEF0123456789ull;
  m.step_begin = step_begin;
  m.final = final;
  m.time_limit = final;
  for (int e = 0; e < K; ++e) m.env_ids.push_back(100 + e);
  return m;
}

TEST(TrajectoryTest, EncodeThenDecodeRestoresEveryRowBitForBit) {
  const int C = 5, K = 3, N = 4, D = 7, T = 10, M = 2, n = 4, t0 = 6;
  const rl::RolloutBatch c = RandomChunk(C, K, N, D, 11);
  msg::TrajectorySegment s;
  EncodeSegment(Meta(1, t0, true, K), c, n, &s);
  EXPECT_EQ(s.num_steps(), static_cast<uint32_t>(n));
  EXPECT_EQ(s.start_id(), 0xABCDEF0123456789ull);
  EXPECT_TRUE(s.time_limit());
  ASSERT_EQ(s.env_ids_size(), K);
  EXPECT_EQ(s.env_ids(2), 102u);
  // The episode ends at the last row of a time-limit chunk, nowhere else.
  for (int i = 0; i < n * K; ++i)
    EXPECT_EQ(s.done()[i], i >= (n - 1) * K ? 1 : 0) << i;

  rl::RolloutBatch b;
  b.Resize(T, K, M, N, D);
  ASSERT_TRUE(CheckSegment(s, b).ok()) << CheckSegment(s, b).message();
  DecodeSegment(s, &b);
  for (int i = 0; i < n; ++i) {
    for (int e = 0; e < K; ++e) {
      const size_t src = c.StepIndex(i, e, 0), dst = b.StepIndex(t0 + i, e, 1);
      EXPECT_EQ(0, std::memcmp(&c.obs[src * D], &b.obs[dst * D], 4 * D));
      EXPECT_EQ(0, std::memcmp(&c.vel[src * 3], &b.vel[dst * 3], 4 * 3));
      EXPECT_EQ(0, std::memcmp(&c.pairing[src * N], &b.pairing[dst * N], N));
      EXPECT_EQ(0, std::memcmp(&c.allowed[src * N], &b.allowed[dst * N], N));
      EXPECT_EQ(c.count_lo[src], b.count_lo[dst]);
      EXPECT_EQ(c.count_hi[src], b.count_hi[dst]);
      EXPECT_EQ(c.power[src], b.power[dst]);
      EXPECT_EQ(c.bandwidth[src], b.bandwidth[dst]);
      EXPECT_EQ(c.logp[src], b.logp[dst]);
      EXPECT_EQ(c.reward[src], b.reward[dst]);
      EXPECT_EQ(c.mean_rate[src], b.mean_rate[dst]);
      EXPECT_EQ(c.std_rate[src], b.std_rate[dst]);
      // Agent 0's rows are untouched.
      EXPECT_EQ(b.reward[b.StepIndex(t0 + i, e, 0)], 0.0f);
    }
  }
  // The final observations land in row T.
  for (int e = 0; e < K; ++e) {
    EXPECT_EQ(0, std::memcmp(&c.obs[c.StepIndex(n, e, 0) * D],
                             &b.obs[b.StepIndex(T, e, 1) * D], 4 * D));
  }
}

TEST(TrajectoryTest, CheckNamesTheFieldThatDoesNotFit) {
  const int C = 4, K = 2, N = 3, D = 5;
  const rl::RolloutBatch c = RandomChunk(C, K, N, D, 12);
  rl::RolloutBatch b;
  b.Resize(8, K, 2, N, D);
  msg::TrajectorySegment good;
  EncodeSegment(Meta(0, 4, true, K), c, C, &good);
  ASSERT_TRUE(CheckSegment(good, b).ok());

  auto expect = [&](msg::TrajectorySegment s, const std::string& what) {
    Status st = CheckSegment(s, b);
    EXPECT_FALSE(st.ok()) << what;
    EXPECT_NE(st.message().find(what), std::string::npos) << st.message();
  };
  msg::TrajectorySegment s = good;
  s.mutable_obs()->RemoveLast();
  expect(s, "obs");
  s = good;
  s.set_count_hi(s.count_hi().substr(1));
  expect(s, "count_hi");
  s = good;
  s.mutable_final_obs()->Clear();
  expect(s, "final_obs");
  s = good;
  s.mutable_std_rate()->Add(1.0f);
  expect(s, "std_rate");
  s = good;
  s.set_agent(2);
  expect(s, "agent");
  s = good;
  s.set_step_begin(5);  // rows 5..8 of an 8-row window
  expect(s, "steps");
  s = good;
  s.set_num_gus(4);
  expect(s, "shape");
}

}  // namespace
}  // namespace gamatr::runtime
