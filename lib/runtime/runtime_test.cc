// The runtime's sims and learner over the in-process transport: group
// formation, joins and leaves mid-run, rejected segments, a learner
// restart, and when weights are applied. Every process of a test runs as a
// thread on one LocalHub.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "bus/metrics.h"
#include "bus/topics.h"
#include "bus/transport.h"
#include "env/env.h"
#include "runtime/epoch_file.h"
#include "runtime/learner_service.h"
#include "runtime/sim_worker.h"
#include "runtime/trajectory.h"
#include "runtime/weights.h"

namespace gamatr::runtime {
namespace {

using std::chrono::steady_clock;

LearnerServiceOptions SmallRun(int iterations) {
  LearnerServiceOptions o;
  o.run.run = "rt";
  o.run.scenario = "paper-2x8";
  o.run.env["T_max"] = "20";
  o.run.seed = 5;
  o.train.algo = "hatrpo";
  o.train.actor_hidden = 16;
  o.train.critic_hidden = 16;
  o.train.rollout_steps = 10;  // two windows per episode
  o.train.critic_epochs = 1;
  o.train.cg_iters = 2;
  o.iterations = iterations;
  o.iteration_timeout_s = 3;
  return o;
}

struct SimProc {
  std::unique_ptr<bus::LocalTransport> transport;
  std::unique_ptr<SimWorker> worker;
  std::atomic<bool> stop{false};
  std::thread thread;
  Status result;
};

struct LearnerProc {
  std::unique_ptr<bus::LocalTransport> transport;
  std::unique_ptr<LearnerService> service;
  std::atomic<bool> stop{false};
  std::thread thread;
  Status result;
  std::mutex mu;
  std::vector<IterationReport> reports;
  int reported() {
    std::lock_guard<std::mutex> l(mu);
    return static_cast<int>(reports.size());
  }
};

class Cluster {
 public:
  ~Cluster() {
    for (auto& s : sims_) Stop(s.get(), false);
  }
  bus::LocalHub* hub() { return &hub_; }

  SimProc* AddSim(int K) {
    auto p = std::make_unique<SimProc>();
    SimOptions o;
    o.num_envs = K;
    o.peer_timeout_s = 2;
    o.hello_every_s = 0.5;
    o.chunk_steps = 4;  // several chunks per window
    p->transport = std::make_unique<bus::LocalTransport>(&hub_);
    p->worker = std::make_unique<SimWorker>(o, p->transport.get());
    SimProc* raw = p.get();
    p->thread =
        std::thread([raw] { raw->result = raw->worker->Run(raw->stop); });
    sims_.push_back(std::move(p));
    return raw;
  }
  // Stops a sim; `gone`: its liveliness is lost (the hello instance is
  // disposed), as when a process dies.
  void Stop(SimProc* p, bool gone) {
    if (!p->thread.joinable()) return;
    p->stop = true;
    p->thread.join();
    if (gone) hub_.Gone(bus::kHelloTopic, p->worker->instance());
  }

  // Starts a learner; a watchdog stops it after `limit_s`.
  std::unique_ptr<LearnerProc> StartLearner(const LearnerServiceOptions& o,
                                            double limit_s = 25) {
    auto l = std::make_unique<LearnerProc>();
    l->transport = std::make_unique<bus::LocalTransport>(&hub_);
    l->service = std::make_unique<LearnerService>(o, l->transport.get());
    LearnerProc* raw = l.get();
    l->service->set_on_iteration([raw](const IterationReport& r) {
      std::lock_guard<std::mutex> g(raw->mu);
      raw->reports.push_back(r);
      return Status::Ok();
    });
    l->thread = std::thread([raw, limit_s] {
      std::atomic<bool> done{false};
      std::thread watchdog([raw, &done, limit_s] {
        const auto end =
            steady_clock::now() + std::chrono::duration<double>(limit_s);
        while (!done && steady_clock::now() < end)
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        raw->stop = true;
      });
      raw->result = raw->service->Run(raw->stop);
      done = true;
      watchdog.join();
    });
    return l;
  }
  // Waits for a learner's end; its Hello is then gone, as when its process
  // exits.
  void Join(LearnerProc* l) {
    if (!l->thread.joinable()) return;
    l->thread.join();
    hub_.Gone(bus::kHelloTopic, l->service->instance());
  }

 private:
  bus::LocalHub hub_;
  std::vector<std::unique_ptr<SimProc>> sims_;
};

// An empty directory of this test process (removed first if left over).
std::string FreshDir(const std::string& name) {
  const std::string dir =
      testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Waits (sleeping in small steps) until pred() or the timeout.
template <typename Pred>
bool WaitFor(Pred pred, double timeout_s = 20) {
  const auto end =
      steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

// A test's own end of the bus: it can say Hello as a sim that never acts,
// read the learner's control messages and publish anything.
class Probe {
 public:
  explicit Probe(bus::LocalHub* hub) : t_(hub) {
    EXPECT_TRUE(t_.Subscribe(bus::kControlTopic).ok());
  }
  // A sim's Hello; with `assign`, reporting the slot it gives `instance`.
  void Hello(const std::string& instance, int K,
             const msg::Control* assign = nullptr) {
    msg::Hello h;
    h.set_role("sim");
    h.set_instance(instance);
    h.mutable_sim()->set_num_envs(K);
    for (int i = 0; assign && i < assign->slots_size(); ++i) {
      if (assign->slots(i).instance() != instance) continue;
      h.mutable_slot()->set_learner(assign->learner());
      h.mutable_slot()->set_worker(assign->slots(i).worker());
      h.mutable_slot()->set_agent(assign->slots(i).agent());
    }
    ASSERT_TRUE(t_.Publish(bus::kHelloTopic, instance, h, 1).ok());
  }
  // The next control message of `kind` that pred accepts.
  template <typename Pred>
  bool Next(msg::Control::Kind kind, Pred pred, msg::Control* out,
            double timeout_s = 20) {
    const auto end =
        steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      // Messages are taken in order; those after the match stay queued.
      while (!queue_.empty()) {
        bus::Incoming m = std::move(queue_.front());
        queue_.pop_front();
        const auto* c = dynamic_cast<const msg::Control*>(m.msg.get());
        if (!m.valid || c == nullptr) continue;
        if (c->kind() == kind && pred(*c)) {
          *out = *c;
          return true;
        }
      }
      if (steady_clock::now() > end) return false;
      std::vector<bus::Incoming> in;
      if (!t_.Receive(&in, 0.05).ok()) return false;
      for (auto& m : in) queue_.push_back(std::move(m));
    }
  }
  bus::Transport* transport() { return &t_; }

 private:
  bus::LocalTransport t_;
  std::deque<bus::Incoming> queue_;
};

std::vector<int64_t> Versions(int from, int to) {
  std::vector<int64_t> v;
  for (int i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST(RuntimeTest, TwoSimsFormAGroupAndTakeWeightsOnlyAtIterationStarts) {
  Cluster c;
  SimProc* a = c.AddSim(2);
  SimProc* b = c.AddSim(2);
  auto l = c.StartLearner(SmallRun(4));
  // After the first iteration, weights of a version no START names arrive
  // in the middle of the run: no sim may apply them.
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= 1; }));
  Probe probe(c.hub());
  {
    env::EnvParams p;
    ASSERT_TRUE(env::MakeParams("paper-2x8", {{"T_max", "20"}}, &p).ok());
    rl::ActorOptions ao;
    ao.net.obs_dim = env::ObservationDim(p.M, p.N);
    ao.net.num_gus = p.N;
    ao.net.hidden = {16, 16};
    rl::Actor actor(ao);
    rl::PolicyNet named;
    ASSERT_TRUE(rl::CopyToPolicyNet(actor, &named).ok());
    for (int m = 0; m < 2; ++m) {
      ASSERT_TRUE(probe.transport()
                      ->Publish(bus::kWeightsTopic, "rt/" + std::to_string(m),
                                ToWeightsMessage(named, "rt", 1000, m), 1)
                      .ok());
    }
  }
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  const LearnerServiceStats& st = l->service->stats();
  EXPECT_EQ(st.iterations_done, 4);
  EXPECT_EQ(st.discarded_groups, 0);
  EXPECT_EQ(st.bad_segments, 0);
  EXPECT_EQ(st.stale_segments, 0);
  ASSERT_EQ(l->reports.size(), 4u);
  for (const auto& r : l->reports) EXPECT_EQ(r.groups, 1);
  c.Stop(a, false);
  c.Stop(b, false);
  for (SimProc* s : {a, b}) {
    ASSERT_TRUE(s->result.ok()) << s->result.message();
    EXPECT_EQ(s->worker->stats().windows, 4);
    EXPECT_EQ(s->worker->stats().episodes, 2);  // 4 windows of half episodes
    EXPECT_EQ(s->worker->stats().aborted, 0);
    EXPECT_EQ(s->worker->stats().applied_versions, Versions(0, 4));
  }
}

// Runs SmallRun(iterations) with two sims of 2 envs, listening on `topic`:
// every message published there.
std::vector<bus::Incoming> ListenToASmallRun(int iterations,
                                             const char* topic) {
  Cluster c;
  bus::LocalTransport listener(c.hub());
  EXPECT_TRUE(listener.Subscribe(topic).ok());
  SimProc* a = c.AddSim(2);
  SimProc* b = c.AddSim(2);
  auto l = c.StartLearner(SmallRun(iterations));
  c.Join(l.get());
  EXPECT_TRUE(l->result.ok()) << l->result.message();
  c.Stop(a, false);
  c.Stop(b, false);
  std::vector<bus::Incoming> all, in;
  for (;;) {
    in.clear();
    EXPECT_TRUE(listener.Receive(&in, 0.01).ok());
    if (in.empty()) break;
    for (auto& m : in) all.push_back(std::move(m));
  }
  return all;
}

// Each iteration's iteration_episodes metric is its batch's episodes'
// worth of env-steps: 10-step windows of 2 envs in 20-step episodes, 1.0.
TEST(RuntimeTest, EachIterationPublishesTheEpisodesItsBatchPlayed) {
  std::map<int64_t, double> episodes;  // iteration -> value
  for (const bus::Incoming& m : ListenToASmallRun(4, bus::kMetricsTopic)) {
    const auto* metric = dynamic_cast<const msg::Metric*>(m.msg.get());
    if (!m.valid || metric == nullptr ||
        metric->name() != bus::metrics::kIterationEpisodes)
      continue;
    EXPECT_EQ(metric->source(), bus::metrics::kLearner);
    episodes[metric->step()] = metric->value();
  }
  ASSERT_EQ(episodes.size(), 4u);
  int64_t it = 1;
  for (const auto& [step, value] : episodes) {
    EXPECT_EQ(step, it++);
    EXPECT_DOUBLE_EQ(value, 1.0);
  }
}

// In the fixed order each sim has all its envs at one position of a step:
// it publishes one broadcast per step, each naming every env, and none at
// the position where it has no env.
TEST(RuntimeTest, ASimBroadcastsOnlyAtPositionsWhereItHasEnvs) {
  int count[2] = {0, 0};
  for (const bus::Incoming& m : ListenToASmallRun(2, bus::kPairingTopic)) {
    ASSERT_TRUE(m.valid);
    const auto& pb = static_cast<const msg::PairingBroadcast&>(*m.msg);
    ASSERT_LT(pb.agent(), 2u);
    EXPECT_EQ(pb.round(), pb.agent());  // position k = agent k
    EXPECT_EQ(pb.envs_size(), 2);
    ++count[pb.agent()];
  }
  // 2 iterations of 10 steps.
  EXPECT_EQ(count[0], 20);
  EXPECT_EQ(count[1], 20);
}

TEST(RuntimeTest, SimsJoiningMidRunFormASecondGroupOnFreshWorlds) {
  Cluster c;
  c.AddSim(2);
  c.AddSim(2);
  auto l = c.StartLearner(SmallRun(5));
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= 1; }));
  SimProc* x = c.AddSim(2);
  SimProc* y = c.AddSim(2);
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  EXPECT_EQ(l->service->stats().iterations_done, 5);
  EXPECT_EQ(l->service->stats().discarded_groups, 0);
  ASSERT_EQ(l->reports.size(), 5u);
  EXPECT_EQ(l->reports.front().groups, 1);
  EXPECT_EQ(l->reports.back().groups, 2);
  EXPECT_EQ(l->reports.back().env_steps, 10 * 4);  // both groups' envs
  c.Stop(x, false);
  c.Stop(y, false);
  for (SimProc* s : {x, y}) {
    EXPECT_GE(s->worker->stats().windows, 1);
    EXPECT_EQ(s->worker->stats().aborted, 0);
  }
}

TEST(RuntimeTest, AGroupThatBreaksIsDiscardedWhileTheOthersGoOn) {
  Cluster c;
  c.AddSim(2);
  c.AddSim(2);
  // A second group (K = 3) of two sims that never act.
  Probe probe(c.hub());
  probe.Hello("fake-a", 3);
  probe.Hello("fake-b", 3);
  LearnerServiceOptions o = SmallRun(2);
  o.min_workers = 2;
  auto l = c.StartLearner(o);
  msg::Control assign, start;
  ASSERT_TRUE(probe.Next(
      msg::Control::ASSIGN,
      [](const msg::Control& m) {
        int n = 0;
        for (const auto& s : m.slots())
          n += s.instance() == "fake-a" || s.instance() == "fake-b";
        return n == 2;
      },
      &assign));
  uint32_t fake_worker = 0;
  for (const auto& s : assign.slots())
    if (s.instance() == "fake-a") fake_worker = s.worker();
  probe.Hello("fake-a", 3, &assign);  // the slots are taken
  probe.Hello("fake-b", 3, &assign);
  ASSERT_TRUE(probe.Next(
      msg::Control::START_ITERATION,
      [&](const msg::Control& m) {
        for (uint32_t w : m.workers())
          if (w == fake_worker) return true;
        return false;
      },
      &start));
  EXPECT_EQ(start.workers_size(), 2);
  // fake-a dies in the middle of the iteration.
  c.hub()->Gone(bus::kHelloTopic, "fake-a");
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  const LearnerServiceStats& st = l->service->stats();
  EXPECT_EQ(st.iterations_done, 2);
  EXPECT_EQ(st.discarded_groups, 1);
  ASSERT_EQ(l->reports.size(), 2u);
  EXPECT_EQ(l->reports[0].groups, 1);
  EXPECT_EQ(l->reports[0].env_steps, 10 * 2);  // the real group's only
}

TEST(RuntimeTest, TheLearnerServiceRefusesAStaggeredSchedule) {
  LearnerServiceOptions o = SmallRun(1);
  ASSERT_TRUE(o.Validate().ok());
  o.train.stagger = true;
  const Status s = o.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("train.stagger:", 0), 0u) << s.message();
}

TEST(RuntimeTest, TheLearnerTimeoutMustExceedTheHelloPeriod) {
  LearnerServiceOptions o = SmallRun(1);
  o.learner_timeout_s = bus::kHelloPeriodS;
  const Status s = o.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("learner_timeout:", 0), 0u) << s.message();
  o.learner_timeout_s = bus::kHelloPeriodS + 0.5;
  EXPECT_TRUE(o.Validate().ok());
}

TEST(RuntimeTest, ForeignStaleAndMisshapenSegmentsAreRejectedAndCounted) {
  Cluster c;
  c.AddSim(2);
  c.AddSim(2);
  Probe probe(c.hub());
  LearnerServiceOptions o = SmallRun(1);
  o.run.env["T_max"] = "400";  // a long window: the probe acts inside it
  o.train.rollout_steps = 0;
  auto l = c.StartLearner(o);
  msg::Control start;
  ASSERT_TRUE(probe.Next(
      msg::Control::START_ITERATION, [](const msg::Control&) { return true; },
      &start));
  const int K = 2, N = 8, D = env::ObservationDim(2, 8);
  rl::RolloutBatch chunk;
  chunk.Resize(4, K, 1, N, D);
  SegmentMeta meta;
  meta.run = "rt";
  meta.worker = 0;
  meta.agent = 1;
  meta.policy_version = start.policy_version();
  meta.start_id = start.start_id();
  meta.env_ids = {0, 1};
  auto publish = [&](const msg::TrajectorySegment& s) {
    ASSERT_TRUE(
        probe.transport()->Publish(bus::kTrajectoryTopic, "probe", s, 1).ok());
  };
  msg::TrajectorySegment s;
  SegmentMeta foreign = meta;
  foreign.start_id = meta.start_id + 1;
  EncodeSegment(foreign, chunk, 4, &s);
  publish(s);
  SegmentMeta stale = meta;
  stale.policy_version = meta.policy_version - 1;
  EncodeSegment(stale, chunk, 4, &s);
  publish(s);
  // A well-formed segment of another shape (3 envs) does not fit the group.
  rl::RolloutBatch wide;
  wide.Resize(4, 3, 1, N, D);
  SegmentMeta three = meta;
  three.env_ids = {0, 1, 2};
  EncodeSegment(three, wide, 4, &s);
  publish(s);
  // A segment whose arrays disagree with its header is dropped by the
  // transport's check before the learner sees it.
  EncodeSegment(meta, chunk, 4, &s);
  s.mutable_reward()->RemoveLast();
  publish(s);
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  const LearnerServiceStats& st = l->service->stats();
  EXPECT_EQ(st.iterations_done, 1);
  EXPECT_EQ(st.foreign_segments, 1);
  EXPECT_EQ(st.stale_segments, 1);
  EXPECT_EQ(st.bad_segments, 1);
  EXPECT_EQ(st.discarded_groups, 0);
  EXPECT_EQ(l->transport->Rejected()[bus::kTrajectoryTopic].total(), 1);
}

TEST(RuntimeTest, ARestartedLearnerResumesAndTheSimsResync) {
  const std::string dir =
      testing::TempDir() + "/runtime_restart_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  Cluster c;
  SimProc* a = c.AddSim(2);
  SimProc* b = c.AddSim(2);
  LearnerServiceOptions o = SmallRun(3);
  o.checkpoint = dir + "/learner.pt";
  {
    auto l = c.StartLearner(o);
    c.Join(l.get());
    ASSERT_TRUE(l->result.ok()) << l->result.message();
    EXPECT_EQ(l->service->stats().iterations_done, 3);
  }
  // A new learner process on the checkpoint: iteration 3 begins in the
  // middle of episode 1, on fresh worlds.
  o.iterations = 5;
  auto l = c.StartLearner(o);
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  EXPECT_EQ(l->service->stats().iterations_done, 2);
  ASSERT_EQ(l->reports.size(), 2u);
  EXPECT_EQ(l->reports.back().iteration, 5);
  EXPECT_EQ(l->reports.back().groups, 1);
  c.Stop(a, false);
  c.Stop(b, false);
  for (SimProc* s : {a, b}) {
    EXPECT_EQ(s->worker->stats().windows, 5);
    EXPECT_EQ(s->worker->stats().applied_versions, Versions(0, 5));
  }
  std::filesystem::remove_all(dir);
}

// A sim of one of two groups dies and its replacement starts (as under the
// launcher's supervision). Whether the replacement's Hello comes before
// the loss is noticed (it is placed in a group of its own, the broken
// group keeps a vacancy) or after it (it fills the vacancy), the groups
// re-form: both workers run every iteration again.
void RestartedSimRejoins(bool gone_first) {
  Cluster c;
  Probe probe(c.hub());
  std::vector<SimProc*> sims;
  for (int i = 0; i < 4; ++i) sims.push_back(c.AddSim(2));
  LearnerServiceOptions o = SmallRun(1000);
  o.min_workers = 2;
  auto l = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= 2; }));
  {
    std::lock_guard<std::mutex> g(l->mu);
    EXPECT_EQ(l->reports.back().groups, 2);
  }
  SimProc* dead = sims[1];
  c.Stop(dead, false);
  SimProc* fresh = nullptr;
  steady_clock::time_point t_gone;
  if (gone_first) {
    c.hub()->Gone(bus::kHelloTopic, dead->worker->instance());
    t_gone = steady_clock::now();
    fresh = c.AddSim(2);
  } else {
    fresh = c.AddSim(2);
    // The learner places it while the dead sim still holds its slot.
    msg::Control five;
    ASSERT_TRUE(probe.Next(
        msg::Control::ASSIGN,
        [](const msg::Control& m) { return m.slots_size() == 5; }, &five));
    int64_t own = -1;
    std::set<uint32_t> workers;
    for (const auto& s : five.slots()) {
      workers.insert(s.worker());
      if (s.instance() == fresh->worker->instance()) own = s.worker();
    }
    EXPECT_EQ(workers.size(), 3u);
    EXPECT_EQ(own, 2);
    c.hub()->Gone(bus::kHelloTopic, dead->worker->instance());
    t_gone = steady_clock::now();
  }
  // The slot table that follows has the four live sims in workers 0 and 1.
  msg::Control four;
  ASSERT_TRUE(probe.Next(
      msg::Control::ASSIGN,
      [&](const msg::Control& m) {
        if (m.slots_size() != 4) return false;
        for (const auto& s : m.slots())
          if (s.worker() > 1 || s.instance() == dead->worker->instance())
            return false;
        return true;
      },
      &four));
  // Both groups deliver again (before the fix: never), and go on doing so.
  // Iterations that ended before the re-formed table may hold both groups
  // (the dead sim's last window): the search starts after it.
  const int reformed = l->reported();
  auto groups_at = [&](int i) {
    std::lock_guard<std::mutex> g(l->mu);
    return l->reports[i].groups;
  };
  int whole = -1;
  ASSERT_TRUE(WaitFor(
      [&] {
        for (int i = reformed; i < l->reported(); ++i) {
          if (groups_at(i) == 2) {
            whole = i;
            return true;
          }
        }
        return false;
      },
      20));
  testing::Test::RecordProperty(
      "reform_ms",
      static_cast<int>(
          1000 *
          std::chrono::duration<double>(steady_clock::now() - t_gone).count()));
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= whole + 4; }));
  for (int i = whole; i < whole + 4; ++i) EXPECT_EQ(groups_at(i), 2) << i;
  {
    std::lock_guard<std::mutex> g(l->mu);
    EXPECT_EQ(l->reports[whole + 3].sims, 4);
    EXPECT_EQ(l->reports[whole + 3].env_steps, 10 * 4);
  }
  l->stop = true;
  c.Join(l.get());
  EXPECT_TRUE(l->result.ok()) << l->result.message();
  c.Stop(fresh, false);
  EXPECT_GE(fresh->worker->stats().windows, 4);
}

TEST(RuntimeTest, ARestartedSimRejoinsWhenItsPredecessorsLossComesFirst) {
  RestartedSimRejoins(true);
}

TEST(RuntimeTest, ARestartedSimRejoinsWhenItsPredecessorsLossComesLater) {
  RestartedSimRejoins(false);
}

// Assignments that change a sim's slot while its window runs (as when a
// learner of a greater epoch takes the slots the sims held) abandon the
// window and are taken once it has unwound. Here the other learner is an
// impostor that is never heard (no Hello): each time the sims follow it
// the real learner claims an epoch above it and takes them back, and
// training goes on afterwards.
TEST(RuntimeTest, ReassignmentsDuringWindowsAreTakenWhenTheWindowUnwinds) {
  Cluster c;
  Probe p(c.hub());
  SimProc* a = c.AddSim(2);
  SimProc* b = c.AddSim(2);
  auto l = c.StartLearner(SmallRun(1000), 60);
  msg::Control real;
  ASSERT_TRUE(p.Next(
      msg::Control::ASSIGN,
      [](const msg::Control& m) { return m.slots_size() == 2; }, &real));
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= 2; }));
  msg::Control impostor = real;
  impostor.set_learner("impostor-learner");
  const std::string key = real.run() + "/assign";
  constexpr int kToggles = 6;
  for (int i = 0; i < kToggles; ++i) {
    // Above anything the real learner can have claimed by now.
    impostor.set_epoch(1000 * static_cast<uint64_t>(i + 1));
    ASSERT_TRUE(
        p.transport()->Publish(bus::kControlTopic, key, impostor, 1).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(150 + 50 * i));
  }
  // The real learner claimed above the last impostor: the run goes on.
  const int before = l->reported();
  EXPECT_TRUE(WaitFor([&] { return l->reported() >= before + 3; }, 30));
  l->stop = true;
  c.Join(l.get());
  EXPECT_TRUE(l->result.ok()) << l->result.message();
  c.Stop(a, false);
  c.Stop(b, false);
  int64_t aborted = 0;
  for (SimProc* s : {a, b}) {
    ASSERT_TRUE(s->result.ok()) << s->result.message();
    // Every change of learner was taken, at once or after the window; a
    // change that a later one superseded before it was taken counts once.
    EXPECT_GE(s->worker->stats().assignments, 3);
    EXPECT_LE(s->worker->stats().assignments, 1 + 2 * kToggles);
    // The epochs of the windows it ran never went down.
    const auto& e = s->worker->stats().applied_epochs;
    EXPECT_TRUE(std::is_sorted(e.begin(), e.end()));
    EXPECT_GT(e.back(), 1000u * kToggles);
    aborted += s->worker->stats().aborted;
  }
  // How many came mid-window depends on timing (usually 2): recorded, not
  // asserted.
  RecordProperty("windows_abandoned", static_cast<int>(aborted));
}

// A group starts only once each sim reports the slot taken. A group that
// goes silent part-way through an episode (its sims alive but their windows
// abandoned) has no worlds to continue: the iteration's next start puts it
// on fresh worlds.
TEST(RuntimeTest, AGroupDroppedForSilenceStartsAgainOnFreshWorlds) {
  Cluster c;
  Probe probe(c.hub());
  probe.Hello("p0", 2);
  probe.Hello("p1", 2);
  LearnerServiceOptions o = SmallRun(2);
  o.iteration_timeout_s = 1;
  auto l = c.StartLearner(o);
  msg::Control assign;
  ASSERT_TRUE(probe.Next(
      msg::Control::ASSIGN,
      [](const msg::Control& m) { return m.slots_size() == 2; }, &assign));
  // No start before both sims report their slots taken.
  msg::Control early;
  EXPECT_FALSE(probe.Next(
      msg::Control::START_ITERATION, [](const msg::Control&) { return true; },
      &early, 0.5));
  probe.Hello("p0", 2, &assign);
  EXPECT_FALSE(probe.Next(
      msg::Control::START_ITERATION, [](const msg::Control&) { return true; },
      &early, 0.5));
  probe.Hello("p1", 2, &assign);
  // Iteration 0 (steps 0-9 of episode 0) from the probe's two "sims".
  msg::Control start;
  ASSERT_TRUE(probe.Next(
      msg::Control::START_ITERATION,
      [](const msg::Control& m) { return m.iteration() == 0; }, &start));
  const int K = 2, N = 8, D = env::ObservationDim(2, 8), T = 10;
  rl::RolloutBatch chunk;
  chunk.Resize(T, K, 1, N, D);
  // Every step: all GUs allowed, GU 0 taken, a count window of [1, 1].
  std::fill(chunk.allowed.begin(), chunk.allowed.end(), 1);
  for (int i = 0; i < T * K; ++i) {
    chunk.pairing[i * N] = 1;
    chunk.count_lo[i] = chunk.count_hi[i] = 1;
  }
  for (uint32_t agent = 0; agent < 2; ++agent) {
    SegmentMeta meta;
    meta.run = "rt";
    meta.worker = 0;
    meta.agent = agent;
    meta.policy_version = start.policy_version();
    meta.iteration = start.iteration();
    meta.start_id = start.start_id();
    meta.final = true;
    meta.env_ids = {FirstEnvId(0), FirstEnvId(0) + 1};
    msg::TrajectorySegment s;
    EncodeSegment(meta, chunk, T, &s);
    ASSERT_TRUE(probe.transport()
                    ->Publish(bus::kTrajectoryTopic,
                              "rt/0/" + std::to_string(agent), s, 1)
                    .ok());
  }
  // Iteration 1 continues those worlds; the probe lets it time out.
  msg::Control first, again;
  ASSERT_TRUE(probe.Next(
      msg::Control::START_ITERATION,
      [](const msg::Control& m) { return m.iteration() == 1; }, &first));
  EXPECT_EQ(first.first_step(), 10u);
  EXPECT_EQ(first.fresh_workers_size(), 0);
  ASSERT_TRUE(probe.Next(
      msg::Control::START_ITERATION,
      [&](const msg::Control& m) { return m.start_id() != first.start_id(); },
      &again));
  EXPECT_EQ(again.iteration(), 1);
  EXPECT_EQ(again.fresh_workers_size(), 1);
  if (again.fresh_workers_size() == 1) {
    EXPECT_EQ(again.fresh_workers(0), 0u);
  }
  l->stop = true;
  c.Join(l.get());
  EXPECT_TRUE(l->result.ok()) << l->result.message();
  EXPECT_GE(l->service->stats().discarded_groups, 1);
}

// A sim whose heartbeats stop is taken as gone after sim_timeout_s even if
// no liveliness notification comes: its slot is vacated.
TEST(RuntimeTest, ASimWithoutHeartbeatsIsTakenAsGone) {
  Cluster c;
  Probe probe(c.hub());
  probe.Hello("ghost", 2);  // never again
  LearnerServiceOptions o = SmallRun(1000);
  o.sim_timeout_s = 1;
  o.probe_s = 0;  // active at once, before the ghost's heartbeat is stale
  auto l = c.StartLearner(o, 10);
  msg::Control with, without;
  ASSERT_TRUE(probe.Next(
      msg::Control::ASSIGN,
      [](const msg::Control& m) { return m.slots_size() == 1; }, &with));
  const auto t0 = steady_clock::now();
  EXPECT_TRUE(probe.Next(
      msg::Control::ASSIGN,
      [](const msg::Control& m) { return m.slots_size() == 0; }, &without, 5));
  const double waited =
      std::chrono::duration<double>(steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.5);
  l->stop = true;
  c.Join(l.get());
  EXPECT_TRUE(l->result.ok()) << l->result.message();
}

// The failover tests' setting: two sims of K = 2 and a run of 1000
// iterations whose learners share a checkpoint in a fresh directory, which
// is removed at the end, after the sims are stopped. Learners started after
// it end before it.
struct FailoverRun {
  explicit FailoverRun(const std::string& name)
      : dir(FreshDir(name)), a(c.AddSim(2)), b(c.AddSim(2)), o(SmallRun(1000)) {
    o.checkpoint = dir + "/learner.pt";
  }
  ~FailoverRun() {
    StopSims();
    std::filesystem::remove_all(dir);
  }
  void StopSims() {
    c.Stop(a, false);
    c.Stop(b, false);
  }
  std::string dir;
  Cluster c;
  SimProc* a;
  SimProc* b;
  LearnerServiceOptions o;
};

// Failover (learner_service.h): a standby follows the run and takes over
// when the active learner is gone, from the shared checkpoint, with the
// sims as they are (same processes, same slots).
TEST(RuntimeTest, AStandbyTakesOverWhenTheActiveLearnerIsGone) {
  FailoverRun r("runtime_failover");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  auto primary = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return primary->reported() >= 3; }));
  LearnerServiceOptions so = o;
  so.standby = true;
  auto standby = c.StartLearner(so, 60);
  // The standby stands by while the primary trains.
  const int before = primary->reported();
  ASSERT_TRUE(WaitFor([&] { return primary->reported() >= before + 3; }));
  EXPECT_FALSE(standby->service->active());
  EXPECT_EQ(standby->reported(), 0);
  primary->stop = true;
  c.Join(primary.get());  // its Hello is gone
  ASSERT_TRUE(primary->result.ok()) << primary->result.message();
  const int64_t last = primary->service->stats().iterations_done +
                       primary->service->stats().resumed_at;
  ASSERT_TRUE(WaitFor([&] { return standby->reported() >= 3; }));
  standby->stop = true;
  c.Join(standby.get());
  ASSERT_TRUE(standby->result.ok()) << standby->result.message();
  const LearnerServiceStats& ps = primary->service->stats();
  const LearnerServiceStats& ss = standby->service->stats();
  EXPECT_EQ(ps.epoch, 1u);
  EXPECT_EQ(ps.activations, 1);
  EXPECT_EQ(ps.resumed_at, 0);
  EXPECT_EQ(ss.activations, 1);
  EXPECT_EQ(ss.epoch, 2u);
  // It resumed where the primary's final checkpoint left it, and continued.
  EXPECT_EQ(ss.resumed_at, last);
  EXPECT_EQ(standby->reports.front().iteration, last + 1);
  r.StopSims();
  for (SimProc* s : {r.a, r.b}) {
    ASSERT_TRUE(s->result.ok()) << s->result.message();
    const auto& e = s->worker->stats().applied_epochs;
    ASSERT_FALSE(e.empty());
    EXPECT_TRUE(std::is_sorted(e.begin(), e.end()));
    EXPECT_EQ(e.front(), 1u);
    EXPECT_EQ(e.back(), 2u);
    // The same sims, each assigned once per learner: the standby kept
    // the slots they had.
    EXPECT_EQ(s->worker->stats().assignments, 2);
  }
}

// Two learners of one run: one started while the other is active stands by;
// two started at once without a probe end with one active (both may claim
// an epoch, and the lower stands down), and no sim ever goes back to the
// older one's weights.
TEST(RuntimeTest, OfTwoLearnersOneIsActiveAndTheSimsNeverGoBack) {
  FailoverRun r("runtime_split");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  {
    auto first = c.StartLearner(o, 60);
    ASSERT_TRUE(WaitFor([&] { return first->reported() >= 2; }));
    auto second = c.StartLearner(o, 60);  // not a standby: it probes
    const int before = first->reported();
    ASSERT_TRUE(WaitFor([&] { return first->reported() >= before + 4; }));
    EXPECT_FALSE(second->service->active());
    EXPECT_EQ(second->reported(), 0);
    EXPECT_EQ(second->service->activations(), 0);
    second->stop = true;
    c.Join(second.get());
    first->stop = true;
    c.Join(first.get());
    ASSERT_TRUE(first->result.ok()) << first->result.message();
    ASSERT_TRUE(second->result.ok()) << second->result.message();
  }
  // Both at once, neither listening first: both claim an epoch, the lower
  // one hears the greater and stands down.
  o.probe_s = 0;
  auto x = c.StartLearner(o, 60);
  auto y = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return x->reported() + y->reported() >= 6; }));
  ASSERT_TRUE(
      WaitFor([&] { return x->service->active() != y->service->active(); }));
  LearnerProc* winner = x->service->active() ? x.get() : y.get();
  LearnerProc* loser = winner == x.get() ? y.get() : x.get();
  const int loser_reports = loser->reported();
  const int before = winner->reported();
  ASSERT_TRUE(WaitFor([&] { return winner->reported() >= before + 3; }));
  EXPECT_EQ(loser->reported(), loser_reports);  // it trains no more
  x->stop = y->stop = true;
  c.Join(x.get());
  c.Join(y.get());
  EXPECT_GT(winner->service->stats().epoch, loser->service->stats().epoch);
  // The loser became active and stood down, or (it heard the winner's Hello
  // first) stood by without becoming active.
  const LearnerServiceStats& ls = loser->service->stats();
  EXPECT_TRUE((ls.activations == 1 && ls.stand_downs == 1) ||
              (ls.activations == 0 && ls.stand_downs == 0))
      << ls.activations << " activations, " << ls.stand_downs << " stand-downs";
  RecordProperty("loser_activated", static_cast<int>(ls.activations));
  EXPECT_EQ(winner->service->stats().stand_downs, 0);
  r.StopSims();
  for (SimProc* s : {r.a, r.b}) {
    const auto& e = s->worker->stats().applied_epochs;
    EXPECT_TRUE(std::is_sorted(e.begin(), e.end()));
    EXPECT_EQ(e.back(), winner->service->stats().epoch);
    RecordProperty("fenced_samples",
                   static_cast<int>(s->worker->stats().fenced));
  }
}

// A learner whose epoch file another has claimed writes no checkpoint over
// the other's: it stands down, and with no active learner heard it takes
// the run again after learner_timeout_s, with a greater epoch.
TEST(RuntimeTest, ALearnerFencedByTheEpochFileWritesNoCheckpoint) {
  FailoverRun r("runtime_fence");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  o.learner_timeout_s = 2.5;  // just over the Hello period
  auto l = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= 2; }));
  uint64_t claimed = 0;
  std::string bytes;
  {
    // Under the epoch file's lock, so no checkpoint write is half done.
    EpochFile f(o.checkpoint + ".epoch");
    ASSERT_TRUE(f.Claim(0, "learner-intruder", &claimed).ok());
    std::ifstream in(o.checkpoint, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  EXPECT_EQ(claimed, 2u);
  ASSERT_TRUE(WaitFor([&] { return l->service->stand_downs() == 1; }, 10));
  {
    std::ifstream in(o.checkpoint, std::ios::binary);
    const std::string now(std::istreambuf_iterator<char>(in), {});
    EXPECT_TRUE(now == bytes) << "the fenced learner wrote its checkpoint";
  }
  // No intruder is heard: it takes the run again.
  ASSERT_TRUE(WaitFor([&] { return l->service->activations() == 2; }));
  const int before = l->reported();
  ASSERT_TRUE(WaitFor([&] { return l->reported() >= before + 2; }));
  l->stop = true;
  c.Join(l.get());
  ASSERT_TRUE(l->result.ok()) << l->result.message();
  EXPECT_EQ(l->service->stats().epoch, 3u);
}

// Of two standbys the one standing by the longer takes over; the other
// stays a standby (no second activation, no second resume).
TEST(RuntimeTest, OfTwoStandbysTheSeniorTakesOver) {
  FailoverRun r("runtime_senior");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  auto primary = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return primary->reported() >= 2; }));
  LearnerServiceOptions so = o;
  so.standby = true;
  auto senior = c.StartLearner(so, 60);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto junior = c.StartLearner(so, 60);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  primary->stop = true;
  c.Join(primary.get());
  ASSERT_TRUE(WaitFor([&] { return senior->reported() >= 3; }));
  EXPECT_EQ(junior->service->activations(), 0);
  EXPECT_FALSE(junior->service->active());
  senior->stop = junior->stop = true;
  c.Join(senior.get());
  c.Join(junior.get());
  EXPECT_EQ(senior->service->stats().activations, 1);
  EXPECT_EQ(senior->service->stats().epoch, 2u);
}

// A learner restarted after a crash, beside a live standby that has heard
// the crashed one and waits out its lease: the newcomer does not hear the
// crashed learner (a dead writer's Hello reaches no new reader), but hears
// the standby follow it, so it stands by, and the standby takes over alone
// (one activation, one resume). At the start of a run, with no active
// learner followed, a learner started beside a standby is the active one.
TEST(RuntimeTest, ALearnerRestartedBesideAFollowingStandbyStandsBy) {
  FailoverRun r("runtime_restart_beside_standby");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  // The crashed one's silence, then the takeover (Hellos come every 2 s).
  o.learner_timeout_s = 3;
  LearnerServiceOptions so = o;
  so.standby = true;
  auto standby = c.StartLearner(so, 60);
  // The crashed learner: heard by the standby once, as active, then silent.
  bus::LocalTransport crashed(c.hub());
  msg::Hello h;
  h.set_role("learner");
  h.set_instance("learner-crashed");
  h.mutable_learner()->set_run(o.run.run);
  h.mutable_learner()->set_epoch(1);
  h.mutable_learner()->set_active(true);
  bus::LocalTransport watch(c.hub());
  ASSERT_TRUE(watch.Subscribe(bus::kHelloTopic).ok());
  ASSERT_TRUE(crashed.Publish(bus::kHelloTopic, "learner-crashed", h, 1).ok());
  // Until the standby says it follows the crashed learner.
  ASSERT_TRUE(WaitFor([&] {
    std::vector<bus::Incoming> in;
    if (!watch.Receive(&in, 0.1).ok()) return false;
    for (const bus::Incoming& m : in) {
      const auto* hello = dynamic_cast<const msg::Hello*>(m.msg.get());
      if (hello && hello->instance() == standby->service->instance() &&
          hello->learner().follows() == 1)
        return true;
    }
    return false;
  }));
  c.hub()->Unlatch(bus::kHelloTopic, "learner-crashed");
  o.probe_s = 0.2;  // it would activate well before the standby
  auto restarted = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return standby->reported() >= 3; }));
  EXPECT_EQ(restarted->service->activations(), 0);
  EXPECT_FALSE(restarted->service->active());
  EXPECT_EQ(restarted->reported(), 0);
  standby->stop = restarted->stop = true;
  c.Join(standby.get());
  c.Join(restarted.get());
  ASSERT_TRUE(standby->result.ok()) << standby->result.message();
  ASSERT_TRUE(restarted->result.ok()) << restarted->result.message();
  EXPECT_EQ(standby->service->stats().activations, 1);
  EXPECT_EQ(standby->service->stats().epoch, 2u);
  EXPECT_EQ(standby->service->stats().stand_downs, 0);
  EXPECT_EQ(restarted->service->stats().stand_downs, 0);
}

// At the start of a run a standby follows no one: a learner started after
// it is the active one, and the standby stays a standby.
TEST(RuntimeTest, ALearnerStartedAfterAStandbyIsTheActiveOne) {
  FailoverRun r("runtime_start_beside_standby");
  Cluster& c = r.c;
  LearnerServiceOptions& o = r.o;
  o.learner_timeout_s = 3;  // Hellos come every 2 s
  LearnerServiceOptions so = o;
  so.standby = true;
  auto standby = c.StartLearner(so, 60);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  o.probe_s = 0.2;
  auto primary = c.StartLearner(o, 60);
  ASSERT_TRUE(WaitFor([&] { return primary->reported() >= 3; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));  // > timeout
  EXPECT_EQ(standby->service->activations(), 0);
  EXPECT_EQ(standby->reported(), 0);
  standby->stop = primary->stop = true;
  c.Join(standby.get());
  c.Join(primary.get());
  ASSERT_TRUE(primary->result.ok()) << primary->result.message();
  ASSERT_TRUE(standby->result.ok()) << standby->result.message();
  EXPECT_EQ(primary->service->stats().activations, 1);
  EXPECT_EQ(primary->service->stats().stand_downs, 0);
}

// The in-process transport with recorders that are absent until Open():
// WaitForReaders times out as DDS would, with the count reached, and
// records the topics it was asked about.
class RecorderGate : public bus::Transport {
 public:
  explicit RecorderGate(bus::LocalHub* hub) : t_(hub) {}
  void Open() { open_ = true; }
  std::set<std::string> waited() {
    std::lock_guard<std::mutex> l(mu_);
    return waited_;
  }
  Status Subscribe(const std::string& topic) override {
    return t_.Subscribe(topic);
  }
  Status IgnoreOwn(const std::string& topic) override {
    return t_.IgnoreOwn(topic);
  }
  Status Advertise(const std::string& topic) override {
    return t_.Advertise(topic);
  }
  Status Publish(const std::string& topic, const std::string& key,
                 const google::protobuf::Message& m,
                 double timeout_s) override {
    return t_.Publish(topic, key, m, timeout_s);
  }
  Status Receive(std::vector<bus::Incoming>* out, double timeout_s) override {
    return t_.Receive(out, timeout_s);
  }
  std::map<std::string, bus::RejectCounts> Rejected() const override {
    return t_.Rejected();
  }
  int Matched(const std::string& topic) const override {
    return t_.Matched(topic);
  }
  int MatchedOf(const std::string& topic,
                const std::vector<std::string>& names) const override {
    return t_.MatchedOf(topic, names);
  }
  Status Drain(const std::string& topic, double timeout_s) override {
    return t_.Drain(topic, timeout_s);
  }
  Status WaitForReaders(const std::string& topic, const std::string& prefix,
                        int n, double timeout_s) override {
    {
      std::lock_guard<std::mutex> l(mu_);
      waited_.insert(topic);
    }
    const auto end =
        steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!open_ && steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (open_) return Status::Ok();
    return Status::Timeout(topic + ": 0 of " + std::to_string(n) + " '" +
                           prefix + "' readers matched");
  }

 private:
  bus::LocalTransport t_;
  std::atomic<bool> open_{false};
  std::mutex mu_;
  std::set<std::string> waited_;
};

// With run.recorders, nothing but Hellos goes out before the recorders
// have matched: the learner waits on its topics before it publishes, each
// sim on its own before its first window. A recorder that never comes
// fails the learner, naming the topic and the option.
TEST(RuntimeTest, ARunWithRecordersPublishesNothingBeforeTheyMatch) {
  bus::LocalHub hub;
  bus::LocalTransport listener(&hub);
  for (const char* t : {bus::kWeightsTopic, bus::kControlTopic,
                        bus::kPairingTopic, bus::kTrajectoryTopic})
    ASSERT_TRUE(listener.Subscribe(t).ok());
  LearnerServiceOptions o = SmallRun(2);
  o.run.recorders = 1;
  o.recorder_wait_s = 20;
  RecorderGate lt(&hub);
  LearnerService learner(o, &lt);
  std::atomic<bool> stop{false};
  Status learner_result;
  std::thread lthread([&] { learner_result = learner.Run(stop); });
  SimOptions so;
  so.num_envs = 2;
  so.peer_timeout_s = 20;
  so.hello_every_s = 0.5;
  std::vector<std::unique_ptr<RecorderGate>> st;
  std::vector<std::unique_ptr<SimWorker>> sims;
  std::vector<std::thread> sthreads;
  std::vector<Status> sim_results(2);
  for (int i = 0; i < 2; ++i) {
    st.push_back(std::make_unique<RecorderGate>(&hub));
    sims.push_back(std::make_unique<SimWorker>(so, st.back().get()));
  }
  for (int i = 0; i < 2; ++i)
    sthreads.emplace_back([&, i] { sim_results[i] = sims[i]->Run(stop); });
  // Stops and joins every thread, also when an assertion returns early.
  struct Joiner {
    std::function<void()> f;
    ~Joiner() { f(); }
  } joiner{[&] {
    stop = true;
    lt.Open();
    for (auto& t : st) t->Open();
    if (lthread.joinable()) lthread.join();
    for (auto& t : sthreads)
      if (t.joinable()) t.join();
  }};
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  std::vector<bus::Incoming> in;
  ASSERT_TRUE(listener.Receive(&in, 0.01).ok());
  EXPECT_TRUE(in.empty()) << in.size() << " messages, the first on "
                          << in.front().topic;
  EXPECT_EQ(lt.waited(), std::set<std::string>{bus::kWeightsTopic});
  lt.Open();
  // The learner's ASSIGN reaches the sims, which now wait in their turn.
  for (auto& t : st)
    ASSERT_TRUE(
        WaitFor([&] { return t->waited().count(bus::kPairingTopic) > 0; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  int sent = 0;
  for (;;) {
    in.clear();
    ASSERT_TRUE(listener.Receive(&in, 0.01).ok());
    if (in.empty()) break;
    for (const auto& m : in)
      sent += m.topic == bus::kPairingTopic || m.topic == bus::kTrajectoryTopic;
  }
  EXPECT_EQ(sent, 0);
  for (auto& t : st) t->Open();
  lthread.join();
  ASSERT_TRUE(learner_result.ok()) << learner_result.message();
  EXPECT_EQ(learner.stats().iterations_done, 2);
  stop = true;
  for (auto& t : sthreads) t.join();
  for (const Status& r : sim_results) EXPECT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(lt.waited(),
            (std::set<std::string>{bus::kWeightsTopic, bus::kControlTopic,
                                   bus::kMetricsTopic}));
  for (auto& t : st)
    EXPECT_EQ(t->waited(),
              (std::set<std::string>{bus::kPairingTopic, bus::kTrajectoryTopic,
                                     bus::kMetricsTopic, bus::kTraceTopic}));

  // No recorder at all: the learner gives up after recorder_wait.
  o.recorder_wait_s = 0.3;
  RecorderGate lonely(&hub);
  LearnerService alone(o, &lonely);
  std::atomic<bool> never{false};
  const Status s = alone.Run(never);
  EXPECT_EQ(s.code(), Status::Code::kTimeout);
  EXPECT_EQ(s.message(),
            "recorders: weights: 0 of 1 'recorder/' readers matched in 0.3 s "
            "(recorder_wait)");
}

}  // namespace
}  // namespace gamatr::runtime
