#include "env/env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "env/channel.h"
#include "env/digest.h"
#include "env/policies.h"

namespace gamatr::env {
namespace {

std::unique_ptr<BatchEnv> MakeEnv(const EnvParams& p, uint64_t seed,
                                  int num_envs = 1, uint32_t first_env = 0) {
  BatchEnv::Options o;
  o.params = p;
  o.seed = seed;
  o.num_envs = num_envs;
  o.first_env_id = first_env;
  std::unique_ptr<BatchEnv> env;
  Status s = BatchEnv::Create(o, &env);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return env;
}

EnvParams Preset(const char* name, std::map<std::string, std::string> kv = {}) {
  EnvParams p;
  Status s = MakeParams(name, kv, &p);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return p;
}

TEST(EnvTest, ObservationDimension) {
  EXPECT_EQ(ObservationDim(2, 8), 4 + 48 + 12 + 2);
  EXPECT_EQ(ObservationDim(4, 16), 4 + 96 + 3 * 20 + 2);
  EXPECT_EQ(ObservationDim(1, 1), 4 + 6 + 2);
  ObsLayout l = MakeObsLayout(3, 9);
  EXPECT_EQ(l.other_base, 4 + 54);
  EXPECT_EQ(l.order, l.dim - 1);
}

TEST(EnvTest, CreateRejectsBadOptions) {
  BatchEnv::Options o;
  o.num_envs = 0;
  std::unique_ptr<BatchEnv> env;
  Status s = BatchEnv::Create(o, &env);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("num_envs:", 0), 0u);
  o.num_envs = 1;
  o.params.N = 1;
  EXPECT_FALSE(BatchEnv::Create(o, &env).ok());
}

TEST(EnvTest, StartPositionsInsideArea) {
  EnvParams p = Preset("paper-4x16");
  auto env = MakeEnv(p, 5, 8);
  for (int e = 0; e < 8; ++e) {
    for (int m = 0; m < p.M; ++m) {
      const double* u = env->UavPos(e, m);
      EXPECT_LE(std::abs(u[0]), 100.0);
      EXPECT_LE(std::abs(u[1]), 100.0);
      EXPECT_GE(u[2], 10.0);
      EXPECT_LE(u[2], 100.0);
    }
    // Different env ids start from different worlds.
    if (e > 0) {
      EXPECT_NE(env->GuPos(e, 0)[0], env->GuPos(0, 0)[0]);
    }
  }
}

// Steps every agent with a fixed velocity, pairing GU k to agent k and the
// rest to the last agent.
void StepFixed(BatchEnv* env, int e, const double* vel, int popt, int bopt) {
  const EnvParams& p = env->params();
  std::vector<uint8_t> pair(p.N);
  std::vector<AgentAction> acts(p.M);
  for (int k = 0; k < p.M; ++k) {
    int a = env->Order(e)[k];
    std::fill(pair.begin(), pair.end(), 0);
    if (k < p.M - 1) {
      // Take the first free GU.
      for (int n = 0; n < p.N; ++n) {
        bool free = true;
        for (int j = 0; j < k; ++j)
          free &= !env->CurrentPairing(e, env->Order(e)[j])[n];
        if (free) {
          pair[n] = 1;
          break;
        }
      }
    } else {
      for (int n = 0; n < p.N; ++n) {
        bool free = true;
        for (int j = 0; j < k; ++j)
          free &= !env->CurrentPairing(e, env->Order(e)[j])[n];
        pair[n] = free;
      }
    }
    ASSERT_TRUE(env->SubmitPairing(e, a, pair.data()).ok());
    acts[k].agent = a;
    std::copy_n(vel, 3, acts[k].velocity);
    acts[k].power_option = popt;
    acts[k].bandwidth_option = bopt;
  }
  ASSERT_TRUE(env->Advance(e, acts.data(), p.M).ok());
}

TEST(EnvTest, UavsAndGusAreClippedAtTheBounds) {
  EnvParams p = Preset("paper-2x8", {{"v_gu_min", "50"}, {"v_gu_max", "60"}});
  auto env = MakeEnv(p, 11);
  double up[3] = {1, 1, 1}, down[3] = {-1, -1, -1};
  for (int t = 0; t < 20; ++t) StepFixed(env.get(), 0, up, 2, 2);
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(env->UavPos(0, m)[0], 100.0);
    EXPECT_EQ(env->UavPos(0, m)[1], 100.0);
    EXPECT_EQ(env->UavPos(0, m)[2], 100.0);
  }
  for (int t = 0; t < 20; ++t) {
    StepFixed(env.get(), 0, down, 2, 2);
    for (int n = 0; n < p.N; ++n) {
      EXPECT_LE(std::abs(env->GuPos(0, n)[0]), 100.0);
      EXPECT_LE(std::abs(env->GuPos(0, n)[1]), 100.0);
    }
  }
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(env->UavPos(0, m)[0], -100.0);
    EXPECT_EQ(env->UavPos(0, m)[1], -100.0);
    EXPECT_EQ(env->UavPos(0, m)[2], 10.0);
  }
  // One step moves at most v_uav_max * interval per axis.
  double half[3] = {0.5, -0.25, 2.0};
  double before[3];
  std::copy_n(env->UavPos(0, 0), 3, before);
  StepFixed(env.get(), 0, half, 2, 2);
  EXPECT_DOUBLE_EQ(env->UavPos(0, 0)[0], before[0] + 10.0);
  EXPECT_DOUBLE_EQ(env->UavPos(0, 0)[1], -100.0);
  EXPECT_DOUBLE_EQ(env->UavPos(0, 0)[2], before[2] + 20.0);
}

TEST(EnvTest, RewardIsMeanMinusLambdaStdOfPairedRates) {
  EnvParams p = Preset("paper-3x9");
  auto env = MakeEnv(p, 3);
  double v[3] = {0.3, -0.2, 0.1};
  for (int opt = 1; opt <= 4; ++opt) {
    StepFixed(env.get(), 0, v, opt, 5 - opt);
    for (int m = 0; m < p.M; ++m) {
      std::vector<double> r;
      for (int n = 0; n < p.N; ++n) {
        if (env->LastPairing(0, m)[n]) r.push_back(env->LastGuRates(0)[n]);
      }
      ASSERT_EQ(static_cast<int>(r.size()), env->LastStep(0, m).num_paired);
      EXPECT_NEAR(env->LastStep(0, m).reward,
                  StdRegularisedReward(r.data(), r.size(), p.lambda), 1e-12);
      for (double x : r) EXPECT_GT(x, 0.0);
    }
  }
}

TEST(EnvTest, SystemRewardIsMeanMinusLambdaStdOverAllGus) {
  EnvParams p = Preset("paper-3x9", {{"reward", "system"}});
  auto env = MakeEnv(p, 3);
  EnvParams own = Preset("paper-3x9");
  auto paper = MakeEnv(own, 3);
  double v[3] = {0.3, -0.2, 0.1};
  for (int opt = 1; opt <= 4; ++opt) {
    StepFixed(env.get(), 0, v, opt, 5 - opt);
    StepFixed(paper.get(), 0, v, opt, 5 - opt);
    // Every GU is served, so LastGuRates holds all N rates.
    const double* r = env->LastGuRates(0);
    const double want = StdRegularisedReward(r, p.N, p.lambda);
    for (int m = 0; m < p.M; ++m) {
      EXPECT_NEAR(env->LastStep(0, m).reward, want, 1e-9);
      // Rates, means and stds are the paper game's.
      EXPECT_EQ(env->LastStep(0, m).mean_mbps, paper->LastStep(0, m).mean_mbps);
      EXPECT_EQ(env->LastStep(0, m).std_mbps, paper->LastStep(0, m).std_mbps);
    }
    EXPECT_NE(paper->LastStep(0, 0).reward, paper->LastStep(0, 1).reward);
  }
}

TEST(EnvTest, ProtocolViolationsAreRefused) {
  EnvParams p = Preset("paper-2x8");
  auto env = MakeEnv(p, 1);
  std::vector<uint8_t> none(8, 0), all(8, 1);
  // Agent 1 is not first.
  EXPECT_FALSE(env->SubmitPairing(0, 1, all.data()).ok());
  // Agent 0 may not take everything nor nothing.
  EXPECT_FALSE(env->SubmitPairing(0, 0, all.data()).ok());
  EXPECT_FALSE(env->SubmitPairing(0, 0, none.data()).ok());
  AgentAction a[2];
  a[0].agent = 0;
  a[1].agent = 1;
  EXPECT_FALSE(env->Advance(0, a, 2).ok());  // pairings missing
  std::vector<uint8_t> first(8, 0);
  first[3] = 1;
  ASSERT_TRUE(env->SubmitPairing(0, 0, first.data()).ok());
  std::vector<uint8_t> rest(8, 1);
  rest[3] = 0;
  rest[5] = 0;
  EXPECT_FALSE(env->SubmitPairing(0, 1, rest.data()).ok());  // leaves GU 5
  rest[5] = 1;
  ASSERT_TRUE(env->SubmitPairing(0, 1, rest.data()).ok());
  a[1].power_option = 5;
  EXPECT_FALSE(env->Advance(0, a, 2).ok());
  a[1].power_option = 1;
  a[1].agent = 0;
  EXPECT_FALSE(env->Advance(0, a, 2).ok());  // agent twice
  a[1].agent = 1;
  EXPECT_TRUE(env->Advance(0, a, 2).ok());
  EXPECT_EQ(env->step(0), 1);
}

TEST(EnvTest, EpisodeEndsAtTMax) {
  EnvParams p = Preset("paper-2x8", {{"T_max", "5"}});
  auto env = MakeEnv(p, 1);
  double v[3] = {0, 0, 0};
  for (int t = 0; t < 5; ++t) {
    EXPECT_FALSE(env->Done(0));
    StepFixed(env.get(), 0, v, 2, 2);
  }
  EXPECT_TRUE(env->Done(0));
  std::vector<float> obs(env->layout().dim);
  env->Observe(0, 0, obs.data());
  EXPECT_FLOAT_EQ(obs[env->layout().time], 1.0f);
  AgentAction a[2];
  a[1].agent = 1;
  env->Reset(0, 1);
  EXPECT_EQ(env->step(0), 0);
  EXPECT_EQ(env->episode(0), 1u);
}

TEST(EnvTest, ResetAtStartsAFreshWorldThatEndsAtTMax) {
  EnvParams p = Preset("paper-2x8", {{"T_max", "10"}, {"random_order", "1"}});
  auto env = MakeEnv(p, 1, 2);
  ASSERT_TRUE(env->ResetAt(1, 3, 7).ok());
  EXPECT_EQ(env->step(1), 7);
  EXPECT_EQ(env->episode(1), 3u);
  // The same start positions as a plain reset of that episode.
  auto ref = MakeEnv(p, 1, 2);
  ref->Reset(1, 3);
  for (int m = 0; m < p.M; ++m)
    EXPECT_EQ(
        std::memcmp(env->UavPos(1, m), ref->UavPos(1, m), 3 * sizeof(double)),
        0);
  std::vector<float> obs(env->layout().dim);
  env->Observe(1, env->Order(1)[0], obs.data());
  EXPECT_FLOAT_EQ(obs[env->layout().time], 0.7f);
  double v[3] = {0, 0, 0};
  for (int t = 7; t < 10; ++t) {
    EXPECT_FALSE(env->Done(1));
    StepFixed(env.get(), 1, v, 2, 2);
  }
  EXPECT_TRUE(env->Done(1));
  EXPECT_FALSE(env->ResetAt(0, 0, 10).ok());
  EXPECT_FALSE(env->ResetAt(0, 0, -1).ok());
  EXPECT_FALSE(env->ResetAt(2, 0, 0).ok());
}

// The state every layout must agree on, as raw bytes: own UAVs, all GUs,
// rewards, and every observation taken during the step.
struct Trace {
  std::vector<double> values;
  std::vector<float> obs;
};

// Drives `n_inst` instances, instance i holding the agents in owners[i],
// through `steps` steps of the random policy. Broadcasts go from the
// instance that holds an agent to every other instance. Agents' Advance
// calls are issued in `advance_order` (a permutation of local agents).
std::vector<Trace> RunLayout(const EnvParams& p, uint64_t seed, int steps,
                             const std::vector<std::vector<int>>& owners,
                             bool reverse_advance) {
  const int M = p.M, N = p.N;
  std::vector<std::unique_ptr<BatchEnv>> inst;
  std::vector<int> holder(M, -1);
  for (size_t i = 0; i < owners.size(); ++i) {
    inst.push_back(MakeEnv(p, seed, 1, 7));
    for (int a : owners[i]) holder[a] = static_cast<int>(i);
  }
  std::unique_ptr<Policy> pol;
  EXPECT_TRUE(MakeBuiltinPolicy("random", &pol).ok());
  std::vector<Trace> per_agent(M);
  std::vector<uint8_t> allowed(N), pair(N);
  std::vector<AgentAction> act(M);
  std::vector<float> obs(inst[0]->layout().dim);
  for (int t = 0; t < steps; ++t) {
    for (int k = 0; k < M; ++k) {
      int a = inst[0]->Order(0)[k];
      BatchEnv& home = *inst[holder[a]];
      PairingMask mask;
      mask.allowed = allowed.data();
      EXPECT_TRUE(home.Mask(0, a, &mask).ok());
      home.Observe(0, a, obs.data());
      per_agent[a].obs.insert(per_agent[a].obs.end(), obs.begin(), obs.end());
      pol->Decide(home, 0, a, mask, pair.data(), &act[a]);
      EXPECT_TRUE(home.SubmitPairing(0, a, pair.data()).ok());
      for (size_t i = 0; i < inst.size(); ++i) {
        if (static_cast<int>(i) == holder[a]) continue;
        EXPECT_TRUE(
            inst[i]->ApplyBroadcast(0, a, pair.data(), home.UavPos(0, a)).ok());
      }
    }
    for (size_t i = 0; i < inst.size(); ++i) {
      std::vector<AgentAction> local;
      for (int a : owners[i]) local.push_back(act[a]);
      if (reverse_advance) std::reverse(local.begin(), local.end());
      EXPECT_TRUE(inst[i]->Advance(0, local.data(), local.size()).ok());
      for (int a : owners[i]) {
        Trace& tr = per_agent[a];
        const double* u = inst[i]->UavPos(0, a);
        tr.values.insert(tr.values.end(), u, u + 3);
        for (int n = 0; n < N; ++n) {
          tr.values.push_back(inst[i]->GuPos(0, n)[0]);
          tr.values.push_back(inst[i]->GuPos(0, n)[1]);
        }
        tr.values.push_back(inst[i]->LastStep(0, a).reward);
        tr.values.push_back(inst[i]->LastStep(0, a).mean_mbps);
      }
    }
  }
  return per_agent;
}

void ExpectBitIdentical(const std::vector<Trace>& a,
                        const std::vector<Trace>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t m = 0; m < a.size(); ++m) {
    ASSERT_EQ(a[m].values.size(), b[m].values.size());
    ASSERT_EQ(a[m].obs.size(), b[m].obs.size());
    EXPECT_EQ(std::memcmp(a[m].values.data(), b[m].values.data(),
                          a[m].values.size() * sizeof(double)),
              0)
        << "agent " << m;
    EXPECT_EQ(std::memcmp(a[m].obs.data(), b[m].obs.data(),
                          a[m].obs.size() * sizeof(float)),
              0)
        << "agent " << m;
  }
}

TEST(EnvTest, SeparateInstancesFedBroadcastsAreBitIdentical) {
  for (const char* preset : {"paper-2x8", "paper-3x9", "paper-4x16"}) {
    for (const char* ro : {"false", "true"}) {
      // The margin field reads the order and the broadcasts: with random
      // orders, it is on.
      EnvParams p = Preset(
          preset, {{"random_order", ro}, {"obs_margin", ro}, {"T_max", "60"}});
      std::vector<int> all(p.M);
      for (int m = 0; m < p.M; ++m) all[m] = m;
      std::vector<std::vector<int>> split(p.M);
      for (int m = 0; m < p.M; ++m) split[m] = {m};
      auto one = RunLayout(p, 99, 50, {all}, false);
      auto many = RunLayout(p, 99, 50, split, false);
      SCOPED_TRACE(std::string(preset) + " random_order=" + ro);
      ExpectBitIdentical(one, many);
      // A mixed layout: agents {0, last} together, the rest apart.
      if (p.M > 2) {
        std::vector<std::vector<int>> mixed = {{0, p.M - 1}};
        for (int m = 1; m < p.M - 1; ++m) mixed.push_back({m});
        ExpectBitIdentical(one, RunLayout(p, 99, 50, mixed, false));
      }
    }
  }
}

TEST(EnvTest, AdvancingAgentsInAnotherOrderIsBitIdentical) {
  EnvParams p = Preset("paper-4x16", {{"random_order", "true"}});
  std::vector<int> all = {0, 1, 2, 3};
  ExpectBitIdentical(RunLayout(p, 5, 40, {all}, false),
                     RunLayout(p, 5, 40, {all}, true));
}

TEST(EnvTest, SameSeedSameEpisodeDifferentSeedDiffers) {
  EnvParams p = Preset("paper-2x8");
  auto a = RunLayout(p, 1, 30, {{0, 1}}, false);
  auto b = RunLayout(p, 1, 30, {{0, 1}}, false);
  auto c = RunLayout(p, 2, 30, {{0, 1}}, false);
  ExpectBitIdentical(a, b);
  EXPECT_NE(a[0].values, c[0].values);
}

TEST(EnvTest, RandomOrderIsAPermutationAndVaries) {
  EnvParams p = Preset("paper-4x16", {{"random_order", "true"}});
  auto env = MakeEnv(p, 17);
  std::set<std::vector<int>> seen;
  double v[3] = {0, 0, 0};
  for (int t = 0; t < 50; ++t) {
    std::vector<int> order(env->Order(0), env->Order(0) + 4);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<int>{0, 1, 2, 3}));
    for (int k = 0; k < 4; ++k) EXPECT_EQ(env->OrderPosition(0, order[k]), k);
    seen.insert(order);
    StepFixed(env.get(), 0, v, 2, 2);
  }
  EXPECT_GT(seen.size(), 5u);
}

TEST(EnvTest, ObservationFollowsLayout) {
  EnvParams p = Preset("paper-3x9");
  auto env = MakeEnv(p, 21);
  const ObsLayout& l = env->layout();
  std::vector<float> obs(l.dim);
  double v[3] = {0, 0, 0};
  StepFixed(env.get(), 0, v, 2, 2);  // agent k took GU k, agent 2 the rest
  // Agent 0 broadcasts GU 0 again; observe agent 1.
  std::vector<uint8_t> pair(9, 0);
  pair[0] = 1;
  ASSERT_TRUE(env->SubmitPairing(0, 0, pair.data()).ok());
  env->Observe(0, 1, obs.data());
  const double* me = env->UavPos(0, 1);
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(me[0] / 100));
  EXPECT_FLOAT_EQ(obs[2], static_cast<float>((me[2] - 55) / 45));
  // Altitude above z_min in units of one step's reach (20 m).
  // tanh to within the float approximation's error (5e-7).
  EXPECT_NEAR(obs[3], std::tanh((me[2] - 10) / 20), 5e-7);
  for (int n = 0; n < 9; ++n) {
    const float* g = &obs[l.gu_base + 6 * n];
    const double dx = env->GuPos(0, n)[0] - me[0];
    const double dy = env->GuPos(0, n)[1] - me[1];
    EXPECT_FLOAT_EQ(g[0], static_cast<float>(dx / 200));
    EXPECT_FLOAT_EQ(g[1], static_cast<float>(dy / 200));
    EXPECT_EQ(g[2], n == 0 ? 0.0f : 1.0f);  // free
    EXPECT_EQ(g[3], n == 1 ? 1.0f : 0.0f);  // mine last step
    EXPECT_NEAR(g[4], std::tanh(dx / 20), 5e-7);
    EXPECT_NEAR(g[5], std::tanh(dy / 20), 5e-7);
  }
  const float* o0 = &obs[l.other_base];  // agent 0, fresh
  EXPECT_EQ(o0[3], 1.0f);
  EXPECT_EQ(o0[4 + 0], 1.0f);
  const float* o2 = &obs[l.other_base + l.other_stride];  // agent 2, last step
  EXPECT_EQ(o2[3], 0.0f);
  EXPECT_EQ(o2[4 + 0], 0.0f);
  EXPECT_EQ(o2[4 + 1], 0.0f);
  EXPECT_EQ(o2[4 + 2], 1.0f);
  EXPECT_FLOAT_EQ(obs[l.time], 1.0f / 1000);
  EXPECT_FLOAT_EQ(obs[l.order], 0.5f);
  for (float x : obs) {
    EXPECT_GE(x, -1.0f);
    EXPECT_LE(x, 1.0f);
  }
}

TEST(EnvTest, NearFieldsAreTanhOfTheOffsetOverOneStepsReach) {
  // UAVs flying diagonally across the area see GU offsets from 0 to
  // beyond saturation; every near field is tanh(d / 20 m) within 5e-7.
  EnvParams p = Preset("paper-4x16", {{"T_max", "40"}});
  auto env = MakeEnv(p, 5);
  const ObsLayout& l = env->layout();
  std::vector<float> obs(l.dim);
  double worst = 0, smallest = 1;
  for (int t = 0; t < 30; ++t) {
    for (int m = 0; m < p.M; ++m) {
      const double* me = env->UavPos(0, m);
      // The observation of a non-current agent reads the same offsets.
      env->Observe(0, m, obs.data());
      worst = std::max(worst, std::abs(obs[3] - std::tanh((me[2] - 10) / 20)));
      for (int n = 0; n < p.N; ++n) {
        const float* g = &obs[l.gu_base + l.gu_stride * n];
        const double dx = env->GuPos(0, n)[0] - me[0];
        const double dy = env->GuPos(0, n)[1] - me[1];
        worst = std::max(worst, std::abs(g[4] - std::tanh(dx / 20)));
        worst = std::max(worst, std::abs(g[5] - std::tanh(dy / 20)));
        smallest = std::min(smallest, std::abs(static_cast<double>(g[4])));
      }
    }
    const double v[3] = {t % 2 ? 20.0 : -20.0, 15.0, 5.0};
    StepFixed(env.get(), 0, v, 2, 2);
  }
  EXPECT_LT(worst, 5e-7);
  EXPECT_LT(smallest, 0.5);  // unsaturated offsets were covered
}

// Agent a's turn in env 0 of two envs of the same world that differ only
// in their observation: `pol` decides in `env`, both take its pairing, and
// its action goes to *act.
void TurnInBoth(BatchEnv* env, BatchEnv* plain, const Policy& pol, int a,
                uint8_t* allowed, uint8_t* pair, AgentAction* act) {
  PairingMask mask;
  mask.allowed = allowed;
  ASSERT_TRUE(env->Mask(0, a, &mask).ok());
  pol.Decide(*env, 0, a, mask, pair, act);
  ASSERT_TRUE(env->SubmitPairing(0, a, pair).ok());
  ASSERT_TRUE(plain->SubmitPairing(0, a, pair).ok());
}

TEST(EnvTest, MarginFieldIsTanhOfTheDistanceGapToLaterUavs) {
  // With obs_margin, GU n's seventh field is tanh((d_later - d_me) / 20 m)
  // within 5e-7: d_me from the observing UAV now, d_later the least
  // distance from the UAVs after it in the order at their positions of the
  // last broadcast (the start of the previous step; the reset positions at
  // step 0); 1 for the last agent. The other fields equal those of the
  // observation without the margin, in the same world.
  EnvParams p =
      Preset("paper-3x9", {{"random_order", "true"}, {"T_max", "40"}});
  EnvParams q = p;
  q.obs_margin = true;
  auto plain = MakeEnv(p, 21);
  auto env = MakeEnv(q, 21);
  const ObsLayout& lp = plain->layout();
  const ObsLayout& l = env->layout();
  ASSERT_TRUE(l.has_margin());
  ASSERT_FALSE(lp.has_margin());
  ASSERT_EQ(l.dim, lp.dim + p.N);
  std::unique_ptr<Policy> pol;
  ASSERT_TRUE(MakeBuiltinPolicy("random", &pol).ok());
  const int M = p.M, N = p.N;
  std::vector<double> last(3 * M), start(3 * M);
  for (int m = 0; m < M; ++m)
    std::copy(env->UavPos(0, m), env->UavPos(0, m) + 3, &last[3 * m]);
  std::vector<float> obs(l.dim), obs_plain(lp.dim);
  std::vector<uint8_t> allowed(N), pair(N);
  std::vector<AgentAction> act(M);
  auto dist = [&](const double* u, int n) {
    const double dx = env->GuPos(0, n)[0] - u[0];
    const double dy = env->GuPos(0, n)[1] - u[1];
    return std::sqrt(dx * dx + dy * dy + u[2] * u[2]);
  };
  double worst = 0;
  int unsaturated = 0, negative = 0;
  for (int t = 0; t < 30; ++t) {
    for (int m = 0; m < M; ++m)
      std::copy(env->UavPos(0, m), env->UavPos(0, m) + 3, &start[3 * m]);
    for (int k = 0; k < M; ++k) {
      const int a = env->Order(0)[k];
      ASSERT_EQ(plain->Order(0)[k], a);
      env->Observe(0, a, obs.data());
      plain->Observe(0, a, obs_plain.data());
      for (int n = 0; n < N; ++n) {
        const float* g = &obs[l.gu_base + l.gu_stride * n];
        const float* h = &obs_plain[lp.gu_base + lp.gu_stride * n];
        for (int f = 0; f < lp.gu_stride; ++f) ASSERT_EQ(g[f], h[f]);
        double want = 1;
        if (k < M - 1) {
          double d_later = 1e300;
          for (int j = k + 1; j < M; ++j)
            d_later = std::min(d_later, dist(&last[3 * env->Order(0)[j]], n));
          want = std::tanh((d_later - dist(env->UavPos(0, a), n)) / 20);
          unsaturated += std::abs(want) < 0.9;
          negative += want < 0;
        }
        worst = std::max(worst, std::abs(g[ObsLayout::kGuMargin] - want));
      }
      for (int i = 0; i < lp.gu_base; ++i) ASSERT_EQ(obs[i], obs_plain[i]);
      for (int i = lp.other_base; i < lp.dim; ++i)
        ASSERT_EQ(obs[i + N], obs_plain[i]);
      ASSERT_NO_FATAL_FAILURE(TurnInBoth(env.get(), plain.get(), *pol, a,
                                         allowed.data(), pair.data(), &act[a]));
    }
    ASSERT_TRUE(env->Advance(0, act.data(), M).ok());
    ASSERT_TRUE(plain->Advance(0, act.data(), M).ok());
    last = start;
  }
  EXPECT_LT(worst, 5e-7);
  EXPECT_GT(unsaturated, 20);  // the test covers the unsaturated range
  EXPECT_GT(negative, 20);     // and GUs nearer to a later UAV
}

// With obs_log_distance, GU n's block gains log(d / 20 m) / 2 (d the 3-D
// distance from the observing UAV) after the margin, if any; every other
// field is as without it, in the same world.
TEST(EnvTest, LogDistanceFieldIsHalfTheLogOfTheDistanceInReaches) {
  for (const bool margin : {false, true}) {
    EnvParams p = Preset("paper-3x9", {{"T_max", "40"}});
    p.obs_margin = margin;
    EnvParams q = p;
    q.obs_log_distance = true;
    auto plain = MakeEnv(p, 23);
    auto env = MakeEnv(q, 23);
    const ObsLayout& lp = plain->layout();
    const ObsLayout& l = env->layout();
    ASSERT_EQ(l.gu_stride, lp.gu_stride + 1);
    ASSERT_EQ(l.gu_log_distance, lp.gu_stride);
    ASSERT_EQ(l.has_margin(), margin);
    ASSERT_EQ(lp.gu_log_distance, -1);
    ASSERT_EQ(l.dim, lp.dim + p.N);
    ASSERT_EQ(l.dim, ObservationDim(p.M, p.N, margin, true));
    std::unique_ptr<Policy> pol;
    ASSERT_TRUE(MakeBuiltinPolicy("random", &pol).ok());
    const int M = p.M, N = p.N;
    std::vector<float> obs(l.dim), obs_plain(lp.dim);
    std::vector<uint8_t> allowed(N), pair(N);
    std::vector<AgentAction> act(M);
    double worst = 0, lo = 1e9, hi = -1e9;
    for (int t = 0; t < 30; ++t) {
      for (int k = 0; k < M; ++k) {
        const int a = env->Order(0)[k];
        env->Observe(0, a, obs.data());
        plain->Observe(0, a, obs_plain.data());
        const double* u = env->UavPos(0, a);
        for (int n = 0; n < N; ++n) {
          const float* g = &obs[l.gu_base + l.gu_stride * n];
          const float* h = &obs_plain[lp.gu_base + lp.gu_stride * n];
          for (int f = 0; f < lp.gu_stride; ++f) ASSERT_EQ(g[f], h[f]);
          const double dx = env->GuPos(0, n)[0] - u[0];
          const double dy = env->GuPos(0, n)[1] - u[1];
          const double want =
              0.5 * std::log(std::sqrt(dx * dx + dy * dy + u[2] * u[2]) / 20);
          worst = std::max(worst, std::abs(g[l.gu_log_distance] - want));
          lo = std::min(lo, want);
          hi = std::max(hi, want);
        }
        for (int i = 0; i < lp.gu_base; ++i) ASSERT_EQ(obs[i], obs_plain[i]);
        for (int i = lp.other_base; i < lp.dim; ++i)
          ASSERT_EQ(obs[i + N], obs_plain[i]);
        ASSERT_NO_FATAL_FAILURE(TurnInBoth(env.get(), plain.get(), *pol, a,
                                           allowed.data(), pair.data(),
                                           &act[a]));
      }
      ASSERT_TRUE(env->Advance(0, act.data(), M).ok());
      ASSERT_TRUE(plain->Advance(0, act.data(), M).ok());
    }
    EXPECT_LT(worst, 5e-7) << "margin " << margin;
    EXPECT_GT(hi - lo, 0.5);  // distances over a factor e of each other
  }
}

TEST(EnvTest, BatchEnvsAreIndependentOfBatchSize) {
  // Env id 7 stepped alone equals env id 7 stepped inside a batch of 4.
  EnvParams p = Preset("paper-2x8");
  auto single = MakeEnv(p, 4, 1, 7);
  auto batch = MakeEnv(p, 4, 4, 5);
  double v[3] = {0.5, 0.1, -0.3};
  for (int t = 0; t < 30; ++t) {
    StepFixed(single.get(), 0, v, 4, 1);
    for (int e = 0; e < 4; ++e) StepFixed(batch.get(), e, v, 4, 1);
  }
  for (int n = 0; n < p.N; ++n) {
    EXPECT_EQ(single->GuPos(0, n)[0], batch->GuPos(2, n)[0]);
  }
  EXPECT_EQ(single->LastStep(0, 1).reward, batch->LastStep(2, 1).reward);
}

// A step takes the log2 of all UAVs' GUs in one call: its rates and
// rewards have the bits of UavRates called for each UAV alone.
TEST(EnvTest, StepRatesEqualUavRatesOfEachUav) {
  EnvParams p = Preset("paper-4x16");
  auto env = MakeEnv(p, 9, 2);
  const ChannelConsts k(p);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> v(-1, 1);
  for (int t = 0; t < 300; ++t) {
    for (int e = 0; e < 2; ++e) {
      const double vel[3] = {v(rng), v(rng), v(rng)};
      // Options 2 and 3 (even, distance) use no draws.
      StepFixed(env.get(), e, vel, 2 + t % 2, 3 - t % 2);
      const double* got = env->LastGuRates(e);
      for (int m = 0; m < p.M; ++m) {
        std::vector<double> gxy, work, rates;
        std::vector<int> gu;
        for (int n = 0; n < p.N; ++n) {
          if (!env->LastPairing(e, m)[n]) continue;
          gu.push_back(n);
          gxy.push_back(env->GuPos(e, n)[0]);
          gxy.push_back(env->GuPos(e, n)[1]);
        }
        const int s = static_cast<int>(gu.size());
        ASSERT_GE(s, 1);
        work.resize(4 * s);
        rates.resize(s);
        const UavRatesResult r =
            UavRates(p, k, env->UavPos(e, m), gxy.data(), s,
                     static_cast<AllocOption>(2 + t % 2),
                     static_cast<AllocOption>(3 - t % 2), nullptr, nullptr,
                     work.data(), rates.data());
        for (int i = 0; i < s; ++i) ASSERT_EQ(got[gu[i]], rates[i]);
        ASSERT_EQ(env->LastStep(e, m).reward, r.reward);
      }
    }
  }
}

// The kernel's arithmetic, pinned: every observation, reward, rate and
// position of 3 envs x 1200 steps (an episode boundary included) under the
// random policy hashes to these values. A change to the env's math that
// moves any bit fails here; one that is meant to must say so and re-pin.
// `state` covers the dynamics alone (rewards, rates, positions). Both were
// re-pinned when the rates' log2 became Log2Doubles (env/fast_math.h),
// which moved the last bits of some rates: channel_test bounds them within
// 3 ulps of the std::log2 rates.
TEST(EnvTest, RolloutDigestIsPinned) {
  struct Case {
    const char* scenario;
    bool random_order_system;
    uint64_t digest;
    uint64_t state;
  };
  const Case cases[] = {
      {"paper-2x8", false, 0xa888c913a99a4072ull, 0xa282fc042194c3b3ull},
      {"paper-2x8", true, 0x787da600cfb61f22ull, 0x17702b56553437f4ull},
      {"paper-3x9", false, 0xc53df45830e81d73ull, 0x363c6a451c42d67aull},
      {"paper-3x9", true, 0x9a57fd678c7c55a4ull, 0xad1706f9ad9c6c60ull},
      {"paper-4x16", false, 0xb96f541eb75292b7ull, 0x1bcdfa6787fbedf6ull},
      {"paper-4x16", true, 0xed6c3c9c68cde344ull, 0x41ee73ebe3fbd27dull},
  };
  for (const Case& c : cases) {
    DigestOptions o;
    o.params = c.random_order_system
                   ? Preset(c.scenario,
                            {{"random_order", "true"}, {"reward", "system"}})
                   : Preset(c.scenario);
    o.seed = 1;
    o.num_envs = 3;
    o.steps = 1200;
    RolloutDigests h;
    ASSERT_TRUE(RolloutDigest(o, &h).ok());
    EXPECT_EQ(h.all, c.digest)
        << c.scenario << " random_order+system " << c.random_order_system
        << std::hex << " got 0x" << h.all;
    EXPECT_EQ(h.state, c.state)
        << c.scenario << " random_order+system " << c.random_order_system
        << std::hex << " got 0x" << h.state;
    EXPECT_NE(h.observations, h.state);
  }
  DigestOptions bad;
  bad.params = Preset("paper-2x8");
  bad.steps = 0;
  RolloutDigests h;
  EXPECT_NE(RolloutDigest(bad, &h).message().find("steps"), std::string::npos);
}

}  // namespace
}  // namespace gamatr::env
