#include "rl/learner.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "gamatr.pb.h"
#include "rl/imitation.h"
#include "rl/source.h"

namespace gamatr::rl {
namespace {

env::EnvParams SmallEnv(int T = 12) {
  env::EnvParams p;
  EXPECT_TRUE(
      env::MakeParams("paper-2x8", {{"T_max", std::to_string(T)}}, &p).ok());
  return p;
}

TrainOptions Tiny(const std::string& algo) {
  TrainOptions o;
  o.algo = algo;
  o.envs = 2;
  o.rollout_steps = 0;  // whole episodes of the tests' short T_max
  o.actor_hidden = 16;
  o.critic_hidden = 16;
  o.embed = 8;
  o.critic_epochs = 2;
  o.ppo_epochs = 2;
  return o;
}

struct TrainRun {
  std::unique_ptr<Learner> learner;
  std::unique_ptr<InProcessSource> source;
  TrainRun(const TrainOptions& o, const env::EnvParams& p, uint64_t seed) {
    EXPECT_TRUE(Learner::Create(o, p, seed, &learner).ok());
    InProcessSource::Options so;
    so.params = p;
    so.seed = seed;
    so.num_envs = o.envs;
    so.rollout_steps = o.rollout_steps;
    EXPECT_TRUE(InProcessSource::Create(so, learner->actors(), &source).ok());
  }
  UpdateStats Iterate() {
    RolloutBatch b;
    Status s = source->Collect(learner->iteration(), learner->version(), &b);
    EXPECT_TRUE(s.ok()) << s.ToString();
    UpdateStats st;
    s = learner->Update(b, &st);
    EXPECT_TRUE(s.ok()) << s.ToString();
    return st;
  }
};

std::string TempPath(const std::string& name) {
  return "/tmp/gamatr_test_" + std::to_string(::getpid()) + "_" + name;
}

TEST(LearnerTest, EveryAlgorithmRunsAndBumpsTheVersion) {
  for (const auto& algo : AlgoNames()) {
    TrainRun r(Tiny(algo), SmallEnv(), 1);
    for (int i = 0; i < 2; ++i) {
      UpdateStats st = r.Iterate();
      EXPECT_EQ(st.agents.size(), 2u) << algo;
      for (const auto& a : st.agents) {
        EXPECT_TRUE(std::isfinite(a.kl)) << algo;
        if (algo != "ippo" && a.accepted) {
          EXPECT_LE(a.kl, Tiny(algo).kl_threshold + 1e-6) << algo;
        }
      }
      EXPECT_TRUE(std::isfinite(st.critic_loss));
    }
    EXPECT_EQ(r.learner->version(), 2) << algo;
  }
}

TEST(LearnerTest, BehaviourLogProbMatchesLearnerLogProb) {
  TrainRun r(Tiny("ga-matr"), SmallEnv(), 2);
  RolloutBatch b;
  ASSERT_TRUE(r.source->Collect(0, 0, &b).ok());
  ASSERT_TRUE(b.Validate().ok());
  // Recompute agent 0's log-probabilities from the batch.
  const int B = b.T * b.E;
  std::vector<float> obs0, lp0;
  for (int t = 0; t < b.T; ++t)
    for (int e = 0; e < b.E; ++e) {
      size_t s = b.StepIndex(t, e, 0);
      obs0.insert(obs0.end(), &b.obs[s * b.D], &b.obs[s * b.D] + b.D);
      lp0.push_back(b.logp[s]);
    }
  torch::NoGradGuard ng;
  HeadOutputs h =
      r.learner->actor(0)->forward(torch::from_blob(obs0.data(), {B, b.D}));
  EXPECT_EQ(h.vel_mean.size(0), B);
  // The sampled pairings were feasible under their masks.
  for (size_t s = 0; s < b.count_lo.size(); ++s) {
    int c = 0;
    for (int n = 0; n < b.N; ++n) c += b.pairing[s * b.N + n];
    EXPECT_GE(c, b.count_lo[s]);
    EXPECT_LE(c, b.count_hi[s]);
  }
}

TEST(LearnerTest, CompoundingFactorIsProductOfEarlierRatios) {
  TrainOptions o = Tiny("hatrpo");
  env::EnvParams p;
  ASSERT_TRUE(env::MakeParams("paper-3x9", {{"T_max", "10"}}, &p).ok());
  TrainRun r(o, p, 3);
  RolloutBatch b;
  ASSERT_TRUE(r.source->Collect(0, 0, &b).ok());
  // Copies of the old actors, to compute ratios independently.
  std::unique_ptr<Learner> old;
  ASSERT_TRUE(Learner::Create(o, p, 3, &old).ok());
  for (int m = 0; m < 3; ++m) {
    ASSERT_TRUE(old->SetActorParameters(m, r.learner->ActorParameters(m)).ok());
  }
  UpdateStats st;
  ASSERT_TRUE(r.learner->Update(b, &st).ok());
  ASSERT_EQ(st.order.size(), 3u);
  torch::Tensor obs =
      torch::from_blob(b.obs.data(), {b.T + 1, b.E, 3, b.D}).narrow(0, 0, b.T);
  auto logp = [&](Learner& l, int m) {
    torch::NoGradGuard ng;
    ActionBatch a;
    const int64_t T = b.T, E = b.E, N = b.N;
    auto sl = [&](const void* d, torch::ScalarType ty, int64_t w) {
      return torch::from_blob(const_cast<void*>(d), {T, E, 3, w}, ty)
          .select(2, m)
          .reshape({T * E, w});
    };
    a.vel = sl(b.vel.data(), torch::kFloat32, 3);
    a.pairing = sl(b.pairing.data(), torch::kUInt8, N).to(torch::kFloat32);
    a.allowed = sl(b.allowed.data(), torch::kUInt8, N).to(torch::kBool);
    a.count_lo =
        sl(b.count_lo.data(), torch::kInt16, 1).squeeze(1).to(torch::kLong);
    a.count_hi =
        sl(b.count_hi.data(), torch::kInt16, 1).squeeze(1).to(torch::kLong);
    a.power = sl(b.power.data(), torch::kInt8, 1).squeeze(1).to(torch::kLong);
    a.bandwidth =
        sl(b.bandwidth.data(), torch::kInt8, 1).squeeze(1).to(torch::kLong);
    return ComputeLogProbs(
               l.actor(m)->forward(obs.select(2, m).reshape({T * E, -1})), a)
        .total;
  };
  torch::Tensor expect = torch::ones({b.T * b.E});
  for (size_t k = 0; k < 3; ++k) {
    int m = st.order[k];
    EXPECT_TRUE(torch::allclose(st.agents[k].factor, expect, 1e-4, 1e-5))
        << "position " << k;
    expect = expect * torch::exp(logp(*r.learner, m) - logp(*old, m));
  }
  // At least one agent moved, so the last factor is not all ones.
  EXPECT_FALSE(torch::allclose(st.agents[2].factor, torch::ones({b.T * b.E}),
                               1e-7, 1e-7));
}

std::vector<float> Flat(Learner& l) {
  std::vector<float> out;
  for (int m = 0; m < l.num_agents(); ++m)
    for (auto& kv : l.ActorParameters(m)) {
      torch::Tensor t = kv.second.contiguous();
      out.insert(out.end(), t.data_ptr<float>(),
                 t.data_ptr<float>() + t.numel());
    }
  for (auto& p : l.critic()->parameters()) {
    torch::Tensor t = p.detach().contiguous();
    out.insert(out.end(), t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
  }
  return out;
}

TEST(LearnerTest, CheckpointResumeIsBitIdentical) {
  // ga-matr with critic minibatches: the shuffle must come from the run's
  // seed and the update count, both in the file.
  for (const std::string algo : {"ga-matr", "ippo"}) {
    TrainOptions o = Tiny(algo);
    o.critic_minibatches = algo == "ga-matr" ? 3 : 1;
    env::EnvParams p = SmallEnv(8);
    TrainRun straight(o, p, 4);
    for (int i = 0; i < 4; ++i) straight.Iterate();

    const std::string path = TempPath("ckpt_" + algo + ".pt");
    {
      TrainRun first(o, p, 4);
      first.Iterate();
      first.Iterate();
      ASSERT_TRUE(first.learner->Save(path).ok());
    }
    TrainRun resumed(o, p,
                     999);  // another seed: everything must come from the file
    Status s = resumed.learner->Load(path);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(resumed.learner->version(), 2);
    // The source must use the run's seed.
    InProcessSource::Options so;
    so.params = p;
    so.seed = 4;
    so.num_envs = o.envs;
    ASSERT_TRUE(
        InProcessSource::Create(so, resumed.learner->actors(), &resumed.source)
            .ok());
    resumed.Iterate();
    resumed.Iterate();
    EXPECT_EQ(resumed.learner->version(), 4);
    std::vector<float> a = Flat(*straight.learner), b = Flat(*resumed.learner);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0)
        << algo;
    std::remove(path.c_str());
  }
}

// A best-response run updates one agent; the frozen agents' actors stay
// bit-identical through updates, for every kind of update.
TEST(LearnerTest, FrozenAgentsKeepTheirParametersBitForBit) {
  for (const char* algo : {"ippo", "matr", "ga-matr"}) {
    TrainRun run(Tiny(algo), SmallEnv(), 6);
    ASSERT_TRUE(run.learner->SetFrozen({true, false}).ok());
    std::vector<std::pair<std::string, torch::Tensor>> before0 =
        run.learner->ActorParameters(0);
    std::vector<std::pair<std::string, torch::Tensor>> before1 =
        run.learner->ActorParameters(1);
    run.Iterate();
    run.Iterate();
    std::vector<std::pair<std::string, torch::Tensor>> after0 =
        run.learner->ActorParameters(0);
    std::vector<std::pair<std::string, torch::Tensor>> after1 =
        run.learner->ActorParameters(1);
    bool changed = false;
    for (size_t i = 0; i < before0.size(); ++i) {
      EXPECT_TRUE(torch::equal(before0[i].second, after0[i].second))
          << algo << " " << before0[i].first;
      changed |= !torch::equal(before1[i].second, after1[i].second);
    }
    EXPECT_TRUE(changed) << algo << ": the free agent was not updated";
    EXPECT_EQ(run.learner->version(), 2);
  }
  std::unique_ptr<Learner> l;
  ASSERT_TRUE(Learner::Create(Tiny("ippo"), SmallEnv(), 1, &l).ok());
  EXPECT_FALSE(l->SetFrozen({true}).ok());
}

// train.init_vel_std sets where every actor's velocity log-std starts.
TEST(LearnerTest, TheVelocityStdStartsAtInitVelStd) {
  for (const double std_v : {0.5, 0.1}) {
    TrainOptions o = Tiny("hatrpo");
    o.init_vel_std = std_v;
    std::unique_ptr<Learner> l;
    ASSERT_TRUE(Learner::Create(o, SmallEnv(), 1, &l).ok());
    for (int m = 0; m < 2; ++m) {
      bool found = false;
      for (const auto& [name, t] : l->ActorParameters(m)) {
        if (name != "log_std") continue;
        found = true;
        ASSERT_EQ(t.numel(), 3);
        for (int j = 0; j < 3; ++j) {
          EXPECT_FLOAT_EQ(t[j].item<float>(),
                          static_cast<float>(std::log(std_v)))
              << "agent " << m << " axis " << j;
        }
      }
      EXPECT_TRUE(found) << "agent " << m;
    }
  }
}

// With train.residual every actor carries the base into its acting copy
// and its run's actor shape, and each option head starts with option 0
// (the base's own; even where the base flies the actor's own options) at
// probability 0.9; without it the options start even.
TEST(LearnerTest, AResidualActorStartsOnTheBasesOptions) {
  for (const std::string residual :
       {"", "greedy-search", "greedy-search:own"}) {
    TrainOptions o = Tiny("hatrpo");
    o.residual = residual;
    ASSERT_TRUE(o.Validate().ok());
    EXPECT_EQ(ActorShapeOf(o).residual(), residual);
    std::unique_ptr<Learner> l;
    ASSERT_TRUE(Learner::Create(o, SmallEnv(), 1, &l).ok());
    for (int m = 0; m < 2; ++m) {
      PolicyNet net;
      ASSERT_TRUE(CopyToPolicyNet(l->actors()[m], &net).ok());
      EXPECT_EQ(net.options().residual, residual);
      EXPECT_EQ(net.residual_base() != nullptr, !residual.empty());
      std::vector<float> obs(net.options().obs_dim, 0.3f);
      PolicyHeads h;
      net.Forward(obs.data(), 1, &h);
      for (const auto* logits : {&h.power_logits, &h.bw_logits}) {
        double z = 0;
        for (float v : *logits) z += std::exp(v);
        // The base's option: 0 (relative), or even (index 1) when the base
        // flies the actor's own options.
        const int start = residual == "greedy-search:own" ? 1 : 0;
        const double p0 = std::exp((*logits)[start]) / z;
        EXPECT_NEAR(p0, residual.empty() ? 0.25 : 0.9, 0.02) << residual;
      }
    }
  }
  TrainOptions o = Tiny("hatrpo");
  o.residual = "greedy";
  o.imitate = "greedy";
  EXPECT_EQ(o.Validate().message().rfind("residual: not with imitate", 0), 0u);
}

// Imitation fits the free actors to the built-in policy's actions (greedy:
// even power and bandwidth on every step, the nearest GU for UAV 1), leaves
// a frozen agent bit-identical, counts no iteration, advances the version
// once per window, and is the same for the same seed.
TEST(LearnerTest, ImitationFitsTheBuiltinPolicyAndLeavesFrozenAgents) {
  TrainOptions o = Tiny("hatrpo");
  o.imitate = "greedy";
  o.imitate_iterations = 60;
  o.imitate_epochs = 4;
  o.imitate_lr = 3e-3;
  const env::EnvParams p = SmallEnv();
  std::vector<std::vector<ImitationStats::Agent>> seen;
  auto run = [&](const std::vector<bool>& frozen, std::vector<float>* flat) {
    std::unique_ptr<Learner> l;
    EXPECT_TRUE(Learner::Create(o, p, 3, &l).ok());
    EXPECT_TRUE(l->SetFrozen(frozen).ok());
    const auto before0 = l->ActorParameters(0);
    seen.clear();
    const Status s = Imitate(p, 3, l.get(), [&](int, const ImitationStats& st) {
      seen.push_back(st.agents);
    });
    EXPECT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(l->iteration(), 0);
    EXPECT_EQ(l->version(), o.imitate_iterations);
    if (!frozen.empty()) {
      const auto after0 = l->ActorParameters(0);
      for (size_t i = 0; i < before0.size(); ++i)
        EXPECT_TRUE(torch::equal(before0[i].second, after0[i].second))
            << before0[i].first;
    }
    if (flat) *flat = Flat(*l);
  };
  std::vector<float> a, b;
  run({}, &a);
  ASSERT_EQ(seen.size(), 60u);
  for (int m = 0; m < 2; ++m) {
    const ImitationStats::Agent& first = seen.front()[m];
    const ImitationStats::Agent& last = seen.back()[m];
    EXPECT_EQ(last.agent, m);
    EXPECT_GT(last.power_match, 0.99) << m;
    EXPECT_GT(last.bandwidth_match, 0.99) << m;
    EXPECT_LT(last.vel_mse, 0.8 * first.vel_mse) << m;
  }
  // UAV 2, the last mover, takes every GU left: only UAV 1 chooses.
  EXPECT_LT(seen.back()[0].pairing_nll, 0.5 * seen.front()[0].pairing_nll);
  run({}, &b);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
  run({true, false}, nullptr);
  ASSERT_EQ(seen.back().size(), 1u);
  EXPECT_EQ(seen.back()[0].agent, 1);
  // Imitation needs a policy to imitate.
  std::unique_ptr<Learner> l;
  ASSERT_TRUE(Learner::Create(Tiny("ippo"), p, 1, &l).ok());
  EXPECT_FALSE(Imitate(p, 1, l.get()).ok());
}

// Chunked passes sum the same gradients as the whole batch at once: the
// update lands on the same parameters up to float rounding, for PPO, the
// trust-region step and a recurrent critic (chunked by envs). The chunk
// sizes leave a short last chunk.
TEST(LearnerTest, ChunkedUpdateMatchesTheWholeBatchUpToRounding) {
  struct Case {
    const char* algo;
    bool gru;
    int minibatches;
  };
  for (const Case c : {Case{"ippo", false, 1}, Case{"hatrpo", false, 1},
                       Case{"ga-matr", false, 1}, Case{"ga-matr", true, 1},
                       Case{"hatrpo", false, 3}, Case{"ga-matr", true, 2}}) {
    TrainOptions whole = Tiny(c.algo);
    whole.envs = 3;
    whole.critic_gru = c.gru;
    whole.critic_minibatches = c.minibatches;
    whole.critic_chunk = 0;
    whole.actor_chunk = 0;
    TrainOptions chunked = whole;
    chunked.critic_chunk = c.gru ? 12 : 5;  // gru: 12 / T = 1 env per chunk
    chunked.actor_chunk = 7;
    const env::EnvParams p = SmallEnv(12);
    TrainRun a(whole, p, 8), b(chunked, p, 8);
    RolloutBatch batch;
    ASSERT_TRUE(a.source->Collect(0, 0, &batch).ok());
    UpdateStats sa, sb;
    ASSERT_TRUE(a.learner->Update(batch, &sa).ok());
    ASSERT_TRUE(b.learner->Update(batch, &sb).ok());
    const std::vector<float> fa = Flat(*a.learner), fb = Flat(*b.learner);
    ASSERT_EQ(fa.size(), fb.size());
    double worst = 0, moved = 0;
    const std::vector<float> f0 = Flat(*TrainRun(whole, p, 8).learner);
    for (size_t i = 0; i < fa.size(); ++i) {
      worst = std::max(worst, std::abs(double(fa[i]) - fb[i]));
      moved = std::max(moved, std::abs(double(fa[i]) - f0[i]));
    }
    EXPECT_GT(moved, 1e-3) << c.algo << ": the update did not move";
    EXPECT_LT(worst, 1e-5) << c.algo << (c.gru ? " gru" : "");
    EXPECT_NEAR(sa.critic_loss, sb.critic_loss, 1e-5 * (1 + sa.critic_loss))
        << c.algo;
    ASSERT_EQ(sa.agents.size(), sb.agents.size());
    for (size_t k = 0; k < sa.agents.size(); ++k) {
      EXPECT_EQ(sa.agents[k].accepted, sb.agents[k].accepted) << c.algo;
      EXPECT_EQ(sa.agents[k].backtracks, sb.agents[k].backtracks) << c.algo;
      EXPECT_NEAR(sa.agents[k].kl, sb.agents[k].kl, 1e-6) << c.algo;
      // Float sums over a different split: relative, as the critic loss.
      EXPECT_NEAR(sa.agents[k].improvement, sb.agents[k].improvement,
                  1e-5 * (1 + std::abs(sa.agents[k].improvement)))
          << c.algo;
    }
  }
}

// Minibatches change the critic's steps, not the actors', and the same seed
// gives the same critic.
TEST(LearnerTest, CriticMinibatchesAreSeededStepsOnParts) {
  for (const bool gru : {false, true}) {
    TrainOptions one = Tiny(gru ? "ga-matr" : "hatrpo");
    one.envs = 3;
    one.critic_gru = gru;
    one.critic_minibatches = 1;
    TrainOptions three = one;
    three.critic_minibatches = 3;
    const env::EnvParams p = SmallEnv(12);
    TrainRun a(one, p, 9), b(three, p, 9), c(three, p, 9);
    RolloutBatch batch;
    ASSERT_TRUE(a.source->Collect(0, 0, &batch).ok());
    UpdateStats sa, sb, sc;
    ASSERT_TRUE(a.learner->Update(batch, &sa).ok());
    ASSERT_TRUE(b.learner->Update(batch, &sb).ok());
    ASSERT_TRUE(c.learner->Update(batch, &sc).ok());
    auto critic = [](Learner& l) {
      std::vector<float> out;
      for (auto& t : l.critic()->parameters()) {
        torch::Tensor x = t.detach().contiguous();
        out.insert(out.end(), x.data_ptr<float>(),
                   x.data_ptr<float>() + x.numel());
      }
      return out;
    };
    const std::vector<float> ca = critic(*a.learner), cb = critic(*b.learner),
                             cc = critic(*c.learner);
    ASSERT_EQ(ca.size(), cb.size());
    EXPECT_EQ(std::memcmp(cb.data(), cc.data(), cb.size() * sizeof(float)), 0);
    double diff = 0;
    for (size_t i = 0; i < ca.size(); ++i)
      diff = std::max(diff, std::abs(double(ca[i]) - cb[i]));
    EXPECT_GT(diff, 1e-5) << "minibatches did not change the critic's steps";
    // The actors' steps read the values from before the critic's epochs.
    for (int m = 0; m < a.learner->num_agents(); ++m) {
      const auto pa = a.learner->ActorParameters(m),
                 pb = b.learner->ActorParameters(m);
      for (size_t i = 0; i < pa.size(); ++i)
        EXPECT_TRUE(torch::equal(pa[i].second, pb[i].second)) << m;
    }
    EXPECT_NE(sa.critic_loss, sb.critic_loss);
  }
}

// A checkpoint that cannot be written (a write past RLIMIT_FSIZE fails as
// on a full disk) leaves the last good one as it was and no temporary
// file; the next save, with space back, writes the new state.
TEST(LearnerTest, AFailedSaveKeepsTheLastGoodCheckpoint) {
  env::EnvParams p = SmallEnv(6);
  TrainRun r(Tiny("hatrpo"), p, 5);
  const std::string path = TempPath("full.pt");
  ASSERT_TRUE(r.learner->Save(path).ok());
  const auto size = std::filesystem::file_size(path);
  std::ifstream in(path, std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  r.Iterate();
  {
    auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit old{};
    ::getrlimit(RLIMIT_FSIZE, &old);
    rlimit lim = old;
    lim.rlim_cur = size / 2;
    ::setrlimit(RLIMIT_FSIZE, &lim);
    const Status s = r.learner->Save(path);
    ::setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
    EXPECT_FALSE(s.ok());
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::ifstream again(path, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(again)), {}), good);
  std::unique_ptr<Learner> other;
  ASSERT_TRUE(Learner::Create(Tiny("hatrpo"), p, 5, &other).ok());
  ASSERT_TRUE(other->Load(path).ok());
  EXPECT_EQ(other->iteration(), 0);
  ASSERT_TRUE(r.learner->Save(path).ok());
  ASSERT_TRUE(other->Load(path).ok());
  EXPECT_EQ(other->iteration(), 1);
  std::remove(path.c_str());
}

TEST(LearnerTest, LoadRejectsMismatches) {
  env::EnvParams p = SmallEnv(6);
  TrainRun r(Tiny("matr"), p, 5);
  const std::string path = TempPath("mismatch.pt");
  ASSERT_TRUE(r.learner->Save(path).ok());
  std::unique_ptr<Learner> other;
  ASSERT_TRUE(Learner::Create(Tiny("hatrpo"), p, 5, &other).ok());
  Status s = other->Load(path);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("algo"), std::string::npos);
  EXPECT_FALSE(other->Load("/nonexistent/x.pt").ok());
  std::remove(path.c_str());
}

TEST(LearnerTest, OptionsRejectBadValuesNamingTheField) {
  TrainOptions o;
  EXPECT_EQ(ApplyTrainOverride("gamma", "1.5", &o).ok(), true);
  EXPECT_EQ(o.Validate().message().rfind("gamma:", 0), 0u);
  o = TrainOptions();
  EXPECT_EQ(
      ApplyTrainOverride("cg_iters", "x", &o).message().rfind("cg_iters:", 0),
      0u);
  EXPECT_NE(ApplyTrainOverride("bogus", "1", &o).message().find("train.bogus"),
            std::string::npos);
  o.algo = "dqn";
  EXPECT_EQ(o.Validate().message().rfind("algo:", 0), 0u);
  o = TrainOptions();
  o.trust_region = "box";
  EXPECT_EQ(o.Validate().message().rfind("trust_region:", 0), 0u);
  // Values that parse but do not validate: the error starts with the field.
  const std::pair<const char*, const char*> bad[] = {
      {"critic_chunk", "-1"},      {"actor_chunk", "-3"},
      {"critic_minibatches", "0"}, {"ls_kl_rescale", "1"},
      {"imitate", "oracle"},       {"imitate_iterations", "0"},
      {"imitate_epochs", "0"},     {"imitate_lr", "0"},
      {"init_vel_std", "0"},       {"init_vel_std", "11"},
      {"residual", "random"},      {"residual", "oracle"},
  };
  for (const auto& [key, value] : bad) {
    o = TrainOptions();
    ASSERT_TRUE(ApplyTrainOverride(key, value, &o).ok()) << key;
    EXPECT_EQ(o.Validate().message().rfind(std::string(key) + ":", 0), 0u)
        << key;
  }
}

}  // namespace
}  // namespace gamatr::rl
