#include "rl/source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "rl/learner.h"

namespace gamatr::rl {
namespace {

env::EnvParams Env(const std::string& preset, int T, bool random_order) {
  env::EnvParams p;
  EXPECT_TRUE(env::MakeParams(preset,
                              {{"T_max", std::to_string(T)},
                               {"random_order", random_order ? "1" : "0"}},
                              &p)
                  .ok());
  return p;
}

std::unique_ptr<Learner> Actors(const env::EnvParams& p) {
  TrainOptions o;
  o.algo = "hatrpo";
  o.rollout_steps = 0;  // whole episodes of the tests' short T_max
  o.actor_hidden = 16;
  o.critic_hidden = 16;
  std::unique_ptr<Learner> l;
  EXPECT_TRUE(Learner::Create(o, p, 5, &l).ok());
  return l;
}

std::unique_ptr<InProcessSource> Source(const env::EnvParams& p,
                                        const Learner& l, int rollout_steps) {
  InProcessSource::Options o;
  o.params = p;
  o.seed = 5;
  o.num_envs = 3;
  o.rollout_steps = rollout_steps;
  std::unique_ptr<InProcessSource> s;
  Status st = InProcessSource::Create(o, l.actors(), &s);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return s;
}

// Rows [t0, t0 + n) of every per-step array of `whole` equal rows [0, n) of
// `part`, byte for byte.
template <typename V>
bool SameRows(const V& whole, const V& part, size_t per_step, int t0, int n) {
  return std::memcmp(whole.data() + t0 * per_step, part.data(),
                     sizeof(whole[0]) * per_step * n) == 0;
}

void ExpectWindowOf(const RolloutBatch& whole, const RolloutBatch& w, int t0,
                    const std::string& what) {
  const int n = w.T;
  const size_t s = static_cast<size_t>(whole.E) * whole.M;
  EXPECT_TRUE(SameRows(whole.obs, w.obs, s * whole.D, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.vel, w.vel, s * 3, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.pairing, w.pairing, s * whole.N, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.allowed, w.allowed, s * whole.N, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.count_lo, w.count_lo, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.count_hi, w.count_hi, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.power, w.power, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.bandwidth, w.bandwidth, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.logp, w.logp, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.reward, w.reward, s, t0, n)) << what;
  EXPECT_TRUE(SameRows(whole.mean_rate, w.mean_rate, s, t0, n)) << what;
}

TEST(SourceTest, WindowScheduleCoversEpisodesInOrder) {
  RolloutWindow w = WindowOf(7, 200, 1000);
  EXPECT_EQ(w.episode, 1u);
  EXPECT_EQ(w.first_step, 400);
  EXPECT_EQ(w.steps, 200);
  EXPECT_FALSE(w.ends_episode());
  EXPECT_TRUE(WindowOf(9, 200, 1000).ends_episode());
  RolloutWindow whole = WindowOf(3, 0, 1000);
  EXPECT_EQ(whole.episode, 3u);
  EXPECT_EQ(whole.first_step, 0);
  EXPECT_EQ(whole.steps, 1000);
  EXPECT_TRUE(whole.ends_episode());
}

// An episode collected in 3 iterations of rollout_steps = T_max / 3 equals
// the same episode collected in one, bit for bit; the fourth iteration
// starts the next episode.
TEST(SourceTest, EpisodeSplitOverThreeIterationsEqualsOneCollection) {
  for (bool random_order : {false, true}) {
    for (const char* preset : {"paper-2x8", "paper-3x9"}) {
      const std::string what =
          std::string(preset) + (random_order ? " random order" : " fixed");
      env::EnvParams p = Env(preset, 12, random_order);
      auto l = Actors(p);
      auto whole_src = Source(p, *l, 0);
      auto cut_src = Source(p, *l, 4);
      RolloutBatch whole, next;
      ASSERT_TRUE(whole_src->Collect(0, 0, &whole).ok());
      ASSERT_TRUE(whole_src->Collect(1, 0, &next).ok());
      ASSERT_EQ(whole.T, 12);
      for (int k = 0; k < 3; ++k) {
        RolloutBatch w;
        ASSERT_TRUE(cut_src->Collect(k, 0, &w).ok());
        ASSERT_EQ(w.T, 4);
        EXPECT_EQ(w.episode_length, 12);
        ExpectWindowOf(whole, w, 4 * k, what + " window " + std::to_string(k));
        if (k == 2) {
          // The last window's final observation is the episode's.
          const size_t row = static_cast<size_t>(w.E) * w.M * w.D;
          EXPECT_EQ(std::memcmp(&whole.obs[12 * row], &w.obs[4 * row],
                                sizeof(float) * row),
                    0)
              << what;
        }
      }
      RolloutBatch w3;
      ASSERT_TRUE(cut_src->Collect(3, 0, &w3).ok());
      ExpectWindowOf(next, w3, 0, what + " next episode");
    }
  }
}

// Env e's rows of a (steps and the final observation) equal env e's rows
// of b, byte for byte.
void ExpectEnvRows(const RolloutBatch& a, const RolloutBatch& b, int e,
                   const std::string& what) {
  ASSERT_EQ(a.T, b.T) << what;
  for (int t = 0; t <= a.T; ++t) {
    for (int m = 0; m < a.M; ++m) {
      const size_t i = a.StepIndex(t, e, m), j = b.StepIndex(t, e, m);
      const std::string at = what + " t " + std::to_string(t);
      EXPECT_EQ(
          std::memcmp(&a.obs[i * a.D], &b.obs[j * b.D], sizeof(float) * a.D), 0)
          << at;
      if (t == a.T) continue;  // only the final observation
      EXPECT_EQ(std::memcmp(&a.vel[i * 3], &b.vel[j * 3], sizeof(float) * 3), 0)
          << at;
      EXPECT_EQ(std::memcmp(&a.pairing[i * a.N], &b.pairing[j * b.N], a.N), 0)
          << at;
      EXPECT_EQ(a.power[i], b.power[j]) << at;
      EXPECT_EQ(a.bandwidth[i], b.bandwidth[j]) << at;
      EXPECT_EQ(a.logp[i], b.logp[j]) << at;
      EXPECT_EQ(a.reward[i], b.reward[j]) << at;
    }
  }
}

TEST(SourceTest, StaggerOffsetsSpreadTheEnvsOverAnEpisodeInWholeWindows) {
  // 40 envs x 10 steps of 1000-step episodes: 100 windows per episode.
  std::vector<int64_t> got;
  for (int e = 0; e < 40; ++e) got.push_back(StaggerOffset(e, 40, 10, 1000));
  EXPECT_EQ(got[0], 0);
  EXPECT_EQ(got[1], 20);
  EXPECT_EQ(got[2], 50);
  EXPECT_EQ(got[39], 970);
  for (int e = 1; e < 40; ++e) {
    EXPECT_EQ(got[e] % 10, 0) << e;
    EXPECT_GT(got[e], got[e - 1]) << e;
  }
  // More envs than windows: several envs share an offset.
  EXPECT_EQ(StaggerOffset(1, 4, 10, 20), 0);
  EXPECT_EQ(StaggerOffset(2, 4, 10, 20), 10);
  EXPECT_EQ(StaggerOffset(3, 4, 10, 20), 10);
  // Whole episodes per window: no offset.
  EXPECT_EQ(StaggerOffset(3, 4, 0, 20), 0);
  RolloutWindow w = WindowOf(2, 10, 1000, 970);  // steps 990..999
  EXPECT_EQ(w.episode, 0u);
  EXPECT_EQ(w.first_step, 990);
  EXPECT_TRUE(w.ends_episode());
  w = WindowOf(3, 10, 1000, 970);
  EXPECT_EQ(w.episode, 1u);
  EXPECT_EQ(w.first_step, 0);
}

// A staggered env e, StaggerOffset(e) = k windows ahead, collects in
// iteration i what the unstaggered schedule collects for env e in
// iteration i + k: its first window on a fresh world as a resumed run's,
// then the episode continued, the next one begun at its own step 0. In
// the fixed order every turn's net call covers the same three envs in both
// schedules (in random order the envs of a turn differ, and a call's
// rounding depends on its rows).
TEST(SourceTest, AStaggeredEnvStepsTheWindowsOfItsOffset) {
  for (const char* preset : {"paper-2x8", "paper-3x9"}) {
    const std::string what = preset;
    env::EnvParams p = Env(preset, 12, false);
    auto l = Actors(p);
    InProcessSource::Options o;
    o.params = p;
    o.seed = 5;
    o.num_envs = 3;
    o.rollout_steps = 4;  // 3 windows per episode: offsets 0, 4, 8
    o.stagger = true;
    std::unique_ptr<InProcessSource> staggered;
    ASSERT_TRUE(InProcessSource::Create(o, l->actors(), &staggered).ok());
    std::vector<RolloutBatch> got(4);
    for (int i = 0; i < 4; ++i)
      ASSERT_TRUE(staggered->Collect(i, 0, &got[i]).ok());
    for (int e = 0; e < 3; ++e) {
      const RolloutWindow w0 = staggered->rollout().Window(0, e);
      EXPECT_EQ(w0.first_step, 4 * e) << what;
      EXPECT_EQ(staggered->rollout().Window(3 - e, e).episode, 1u) << what;
      EXPECT_EQ(staggered->rollout().Window(3 - e, e).first_step, 0) << what;
      auto plain = Source(p, *l, 4);
      for (int i = 0; i < 4; ++i) {
        RolloutBatch want;
        ASSERT_TRUE(plain->Collect(i + e, 0, &want).ok());
        ExpectEnvRows(got[i], want, e,
                      what + " env " + std::to_string(e) + " iteration " +
                          std::to_string(i));
      }
    }
  }
}

TEST(SourceTest, ResumedMidEpisodeStartsTheWindowOnAFreshWorld) {
  env::EnvParams p = Env("paper-2x8", 12, false);
  auto l = Actors(p);
  auto src = Source(p, *l, 4);
  RolloutBatch w;
  ASSERT_TRUE(src->Collect(1, 0, &w).ok());  // steps 4..7 of episode 0
  const env::ObsLayout lay = env::MakeObsLayout(p.M, p.N);
  EXPECT_FLOAT_EQ(w.obs[lay.time], 4.0f / 12.0f);
  EXPECT_FLOAT_EQ(w.obs[static_cast<size_t>(4) * w.E * w.M * w.D + lay.time],
                  8.0f / 12.0f);
}

TEST(SourceTest, MeanEpisodeRewardOfAWindowIsScaledToTheEpisode) {
  env::EnvParams p = Env("paper-2x8", 12, false);
  auto l = Actors(p);
  auto src = Source(p, *l, 4);
  RolloutBatch w;
  ASSERT_TRUE(src->Collect(0, 0, &w).ok());
  std::vector<double> got = w.MeanEpisodeReward();
  for (int m = 0; m < p.M; ++m) {
    double sum = 0;
    for (int t = 0; t < w.T; ++t)
      for (int e = 0; e < w.E; ++e) sum += w.reward[w.StepIndex(t, e, m)];
    EXPECT_DOUBLE_EQ(got[m], sum / w.E * 3.0);
  }
}

TEST(SourceTest, AnAgentMayPlayABuiltinPolicy) {
  env::EnvParams p = Env("paper-2x8", 12, false);
  auto l = Actors(p);
  std::unique_ptr<env::Policy> greedy;
  ASSERT_TRUE(env::MakeBuiltinPolicy("greedy", &greedy).ok());
  InProcessSource::Options o;
  o.params = p;
  o.seed = 5;
  o.num_envs = 3;
  o.builtin = {greedy.get(), nullptr};
  std::unique_ptr<InProcessSource> src;
  ASSERT_TRUE(InProcessSource::Create(o, l->actors(), &src).ok());
  RolloutBatch b;
  ASSERT_TRUE(src->Collect(0, 0, &b).ok());
  EXPECT_TRUE(b.Validate().ok());
  // greedy's first mover takes only its nearest GU; the actor's agent takes
  // the rest.
  std::vector<double> gus = b.MeanPairedGus();
  EXPECT_DOUBLE_EQ(gus[0], 1.0);
  EXPECT_DOUBLE_EQ(gus[1], 7.0);
  for (int t = 0; t < b.T; ++t)
    for (int e = 0; e < b.E; ++e) EXPECT_EQ(b.logp[b.StepIndex(t, e, 0)], 0.f);
  o.builtin = {greedy.get()};
  EXPECT_FALSE(InProcessSource::Create(o, l->actors(), &src).ok());
}

// The evaluation episodes are one whole episode per env: a profile of one
// built-in policy collects what RunRollout (gamatr-env rollout) gets from
// that policy with as many envs as episodes, on every UAV (within the
// batch's float rewards), so the grid's
// evaluation report may normalise a checkpoint's evaluation by the
// policy's rollout.
TEST(SourceTest, ABuiltinProfileCollectsTheRolloutOfItsPolicy) {
  for (const char* preset : {"paper-2x8", "paper-3x9"}) {
    env::EnvParams p = Env(preset, 30, true);
    auto l = Actors(p);
    for (const char* name : {"random", "greedy-search"}) {
      std::unique_ptr<env::Policy> policy;
      ASSERT_TRUE(env::MakeBuiltinPolicy(name, &policy).ok());
      InProcessSource::Options o;
      o.params = p;
      o.seed = 1000003;
      o.num_envs = 3;
      o.builtin.assign(p.M, policy.get());
      std::unique_ptr<InProcessSource> src;
      ASSERT_TRUE(InProcessSource::Create(o, l->actors(), &src).ok());
      RolloutBatch b;
      ASSERT_TRUE(src->Collect(0, 0, &b).ok());
      env::RolloutResult r;
      ASSERT_TRUE(env::RunRollout(p, o.seed, *policy, 3, 3, &r).ok());
      const std::vector<double> got = b.MeanEpisodeReward();
      ASSERT_EQ(got.size(), r.mean_episode_reward.size());
      for (int m = 0; m < p.M; ++m) {
        EXPECT_NEAR(got[m], r.mean_episode_reward[m],
                    1e-6 * std::abs(r.mean_episode_reward[m]))
            << preset << " " << name << " uav " << m + 1;
      }
    }
  }
}

TEST(SourceTest, RolloutStepsMustDivideTheEpisode) {
  env::EnvParams p = Env("paper-2x8", 12, false);
  auto l = Actors(p);
  InProcessSource::Options so;
  so.params = p;
  so.seed = 5;
  so.num_envs = 3;
  so.rollout_steps = 5;
  std::unique_ptr<InProcessSource> s;
  Status st = InProcessSource::Create(so, l->actors(), &s);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("rollout_steps"), std::string::npos);
  TrainOptions o;
  o.rollout_steps = 5;
  std::unique_ptr<Learner> bad;
  st = Learner::Create(o, p, 1, &bad);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message().find("rollout_steps: must divide T_max (12), got 5"),
            std::string::npos)
      << st.message();
  o.rollout_steps = -1;
  EXPECT_NE(o.Validate().message().find("rollout_steps"), std::string::npos);
}

}  // namespace
}  // namespace gamatr::rl
