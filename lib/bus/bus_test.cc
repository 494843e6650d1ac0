#include "bus/bus.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "bus/transport.h"
#include "common/clock.h"
#include "gamatr.pb.h"

extern char** environ;

namespace gamatr::bus {
namespace {

// Every test gets its own domain and topic prefix, so concurrent test
// processes never see each other.
BusOptions TestOptions(const std::string& name, int salt = 0) {
  BusOptions o;
  o.domain_id = 1 + static_cast<uint32_t>((::getpid() * 7 + salt) % 200);
  o.topic_prefix = "t" + std::to_string(::getpid()) + "_" + name;
  return o;
}

double Now() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

template <typename T>
std::vector<Sample<T>> TakeValid(Reader<T>& r, size_t want, double timeout_s) {
  std::vector<Sample<T>> out, all;
  const double deadline = Now() + timeout_s;
  while (out.size() < want && Now() < deadline) {
    all.clear();
    EXPECT_TRUE(r.Take(&all, 0.2).ok());
    for (auto& s : all)
      if (s.valid) out.push_back(std::move(s));
  }
  return out;
}

TEST(BusTest, OptionsAreValidated) {
  BusOptions o;
  o.topic_prefix = "bad prefix";
  Participant p;
  Status s = Participant::Open(o, &p);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind("topic_prefix:", 0), 0u);
  o = BusOptions();
  o.domain_id = 999;
  EXPECT_EQ(Participant::Open(o, &p).message().rfind("domain_id:", 0), 0u);
  o = BusOptions();
  Writer<msg::Metric> w;
  ASSERT_TRUE(Participant::Open(TestOptions("opts"), &p).ok());
  EXPECT_FALSE(w.Open(p, "no_such_topic").ok());
}

TEST(BusTest, RoundTripInOneProcess) {
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("rt"), &p).ok());
  Writer<msg::Metric> w;
  Reader<msg::Metric> r;
  ASSERT_TRUE(w.Open(p, kMetricsTopic).ok());
  ASSERT_TRUE(r.Open(p, kMetricsTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 10));
  for (int i = 0; i < 10; ++i) {
    msg::Metric m;
    m.set_source("test");
    m.set_name("reward");
    m.set_step(i);
    m.set_value(i * 1.5);
    (*m.mutable_labels())["uav"] = "1";
    ASSERT_TRUE(w.Publish("test/reward/" + std::to_string(i), m).ok());
  }
  auto got = TakeValid(r, 10, 10);
  ASSERT_EQ(got.size(), 10u);
  std::set<int64_t> steps;
  for (auto& s : got) {
    steps.insert(s.msg.step());
    EXPECT_DOUBLE_EQ(s.msg.value(), s.msg.step() * 1.5);
    EXPECT_EQ(s.msg.labels().at("uav"), "1");
  }
  EXPECT_EQ(steps.size(), 10u);
  EXPECT_EQ(r.rejected().total(), 0u);
}

TEST(BusTest, TakeTimesOutWithoutData) {
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("timeout"), &p).ok());
  Reader<msg::Metric> r;
  ASSERT_TRUE(r.Open(p, kMetricsTopic).ok());
  std::vector<Sample<msg::Metric>> got;
  double t0 = Now();
  ASSERT_TRUE(r.Take(&got, 0.3).ok());
  double dt = Now() - t0;
  EXPECT_TRUE(got.empty());
  EXPECT_GE(dt, 0.25);
  EXPECT_LT(dt, 2.0);
}

pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ),
            0);
  return pid;
}

std::vector<std::string> ToolArgs(const BusOptions& o,
                                  std::vector<std::string> head) {
  std::vector<std::string> a = {std::string(GAMATR_BIN_DIR) + "/gamatr-bus"};
  a.insert(a.end(), head.begin(), head.end());
  a.push_back("--domain");
  a.push_back(std::to_string(o.domain_id));
  a.push_back("--prefix");
  a.push_back(o.topic_prefix);
  return a;
}

TEST(BusTest, RoundTripAcrossTwoProcesses) {
  BusOptions o = TestOptions("xproc");
  pid_t pong = Spawn(ToolArgs(o, {"pong", "--timeout", "30"}));
  Participant p;
  ASSERT_TRUE(Participant::Open(o, &p).ok());
  Writer<msg::Probe> w;
  Reader<msg::Probe> r;
  ASSERT_TRUE(w.Open(p, kPingTopic).ok());
  ASSERT_TRUE(r.Open(p, kPongTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 20));
  // The pong's writer may match after its reader: resend until answered.
  bool answered = false;
  for (int i = 0; i < 100 && !answered; ++i) {
    msg::Probe probe;
    probe.set_sequence(42);
    probe.set_payload("hello across processes");
    ASSERT_TRUE(w.Publish("ping", probe).ok());
    std::vector<Sample<msg::Probe>> got;
    ASSERT_TRUE(r.Take(&got, 0.2).ok());
    for (auto& s : got) {
      if (s.valid && s.msg.sequence() == 42) {
        EXPECT_EQ(s.msg.payload(), "hello across processes");
        answered = true;
      }
    }
  }
  EXPECT_TRUE(answered);
  msg::Probe done;
  done.set_sequence(UINT64_MAX);
  ASSERT_TRUE(w.Publish("ping", done).ok());
  int status = 0;
  waitpid(pong, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

msg::PolicyWeights Weights(int64_t version, int agent, size_t floats) {
  msg::PolicyWeights w;
  w.set_run("test");
  w.set_version(version);
  w.set_agent(agent);
  auto* t = w.add_tensors();
  t->set_name("layer.weight");
  t->add_shape(static_cast<int64_t>(floats));
  for (size_t i = 0; i < floats; ++i)
    t->add_data(static_cast<float>(i % 977) * 0.5f + version);
  w.set_checksum(WeightsChecksum(w));
  return w;
}

TEST(BusTest, LateJoinerGetsLatestWeightsAndControl) {
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("late"), &p).ok());
  Writer<msg::PolicyWeights> ww;
  Writer<msg::Control> cw;
  ASSERT_TRUE(ww.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(cw.Open(p, kControlTopic).ok());
  for (int v = 1; v <= 3; ++v) {
    for (int agent = 0; agent < 2; ++agent) {
      ASSERT_TRUE(
          ww.Publish("test/" + std::to_string(agent), Weights(v, agent, 100))
              .ok());
    }
    msg::Control c;
    c.set_kind(msg::Control::START_ITERATION);
    c.set_iteration(v);
    ASSERT_TRUE(cw.Publish("test/start", c).ok());
  }
  // Readers created after the writes.
  Participant late;
  ASSERT_TRUE(Participant::Open(p.options(), &late).ok());
  Reader<msg::PolicyWeights> wr;
  Reader<msg::Control> cr;
  ASSERT_TRUE(wr.Open(late, kWeightsTopic).ok());
  ASSERT_TRUE(cr.Open(late, kControlTopic).ok());
  auto w = TakeValid(wr, 2, 10);
  auto c = TakeValid(cr, 1, 10);
  ASSERT_EQ(w.size(), 2u);
  for (auto& s : w) EXPECT_EQ(s.msg.version(), 3);  // only the latest per agent
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].msg.iteration(), 3);
}

// Listener mode: the callback takes every sample, those written before the
// listener was set included; a second listener is refused.
TEST(BusTest, ListenerModeTakesEverySample) {
  // The callback's state outlives the reader (declared first).
  std::mutex mu;
  std::condition_variable cv;
  std::vector<int64_t> steps;
  std::vector<Sample<msg::Metric>> got;
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("listener"), &p).ok());
  Writer<msg::Metric> w;
  Reader<msg::Metric> r;
  ASSERT_TRUE(w.Open(p, kMetricsTopic).ok());
  ASSERT_TRUE(r.Open(p, kMetricsTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 10));
  auto metric = [](int i) {
    msg::Metric m;
    m.set_source("test");
    m.set_name("m");
    m.set_step(i);
    return m;
  };
  ASSERT_TRUE(w.Publish("k0", metric(0)).ok());  // before the listener
  ASSERT_TRUE(r.SetOnData([&] {
                 got.clear();
                 ASSERT_TRUE(r.Take(&got, 0).ok());
                 std::lock_guard<std::mutex> lock(mu);
                 for (auto& s : got)
                   if (s.valid) steps.push_back(s.msg.step());
                 cv.notify_all();
               }).ok());
  for (int i = 1; i < 50; ++i)
    ASSERT_TRUE(w.Publish("k" + std::to_string(i), metric(i)).ok());
  {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(10),
                            [&] { return steps.size() >= 50; }));
  }
  std::sort(steps.begin(), steps.end());
  for (int i = 0; i < 50; ++i) EXPECT_EQ(steps[i], i);
  Status again = r.SetOnData([] {});
  EXPECT_FALSE(again.ok());
  EXPECT_NE(again.message().find("listener already set"), std::string::npos);
}

// IgnoreOwn: a transport's own samples do not come back to it (its reader
// does not even match its writer); everyone else's do, and another reader
// gets its samples. After Subscribe it is refused.
TEST(BusTest, IgnoreOwnSkipsTheTransportsOwnSamples) {
  BusOptions o = TestOptions("ignoreown");
  auto check = [](Transport* me, Transport* other, bool dds) {
    ASSERT_TRUE(me->IgnoreOwn(kPairingTopic).ok());
    ASSERT_TRUE(me->Subscribe(kPairingTopic).ok());
    ASSERT_TRUE(other->Subscribe(kPairingTopic).ok());
    ASSERT_TRUE(me->Advertise(kPairingTopic).ok());
    ASSERT_TRUE(other->Advertise(kPairingTopic).ok());
    if (dds) {
      auto* d = static_cast<DdsTransport*>(me);
      ASSERT_TRUE(d->WaitMatched(kPairingTopic, 1, 10));
      EXPECT_EQ(d->Matched(kPairingTopic), 1);  // the other's reader only
    }
    msg::PairingBroadcast mine, theirs;
    mine.set_run("r");
    mine.set_agent(0);
    theirs.set_run("r");
    theirs.set_agent(1);
    ASSERT_TRUE(me->Publish(kPairingTopic, "r/0/0", mine, 5).ok());
    ASSERT_TRUE(other->Publish(kPairingTopic, "r/0/1", theirs, 5).ok());
    auto agents = [](Transport* t, size_t n) {
      std::vector<uint32_t> got;
      const double deadline = MonotonicSeconds() + 10;
      while (got.size() < n && MonotonicSeconds() < deadline) {
        std::vector<Incoming> in;
        EXPECT_TRUE(t->Receive(&in, 0.2).ok());
        for (auto& x : in)
          if (x.valid && x.topic == kPairingTopic)
            got.push_back(
                static_cast<msg::PairingBroadcast*>(x.msg.get())->agent());
      }
      // Anything more would be a sample that should not have come.
      std::vector<Incoming> more;
      EXPECT_TRUE(t->Receive(&more, 0.3).ok());
      for (auto& x : more)
        if (x.valid && x.topic == kPairingTopic)
          got.push_back(
              static_cast<msg::PairingBroadcast*>(x.msg.get())->agent());
      std::sort(got.begin(), got.end());
      return got;
    };
    EXPECT_EQ(agents(me, 1), std::vector<uint32_t>({1}));
    EXPECT_EQ(agents(other, 2), std::vector<uint32_t>({0, 1}));
    Status late = other->IgnoreOwn(kPairingTopic);
    EXPECT_EQ(late.code(), Status::Code::kFailedPrecondition);
  };
  std::unique_ptr<DdsTransport> a, b;
  ASSERT_TRUE(DdsTransport::Open(o, &a).ok());
  ASSERT_TRUE(DdsTransport::Open(o, &b).ok());
  check(a.get(), b.get(), true);
  LocalHub hub;
  LocalTransport la(&hub), lb(&hub);
  check(&la, &lb, false);
}

// Recycled messages are parsed into again: the same object comes back
// with the next sample of its topic, holding that sample only (no field of
// the earlier one left over).
TEST(BusTest, RecycledMessagesAreParsedIntoAgain) {
  BusOptions o = TestOptions("recycle");
  std::unique_ptr<DdsTransport> pub, sub;
  ASSERT_TRUE(DdsTransport::Open(o, &pub).ok());
  ASSERT_TRUE(DdsTransport::Open(o, &sub).ok());
  ASSERT_TRUE(sub->Subscribe(kPairingTopic).ok());
  ASSERT_TRUE(pub->Advertise(kPairingTopic).ok());
  ASSERT_TRUE(pub->WaitMatched(kPairingTopic, 1, 10));
  auto receive_one = [&](Incoming* out) {
    std::vector<Incoming> in;
    const double deadline = MonotonicSeconds() + 10;
    while (in.empty() && MonotonicSeconds() < deadline)
      ASSERT_TRUE(sub->Receive(&in, 0.2).ok());
    ASSERT_EQ(in.size(), 1u);
    *out = std::move(in[0]);
  };
  msg::PairingBroadcast first;
  first.set_run("r");
  first.set_step(3);
  auto* e = first.add_envs();
  e->set_env_id(9);
  e->add_gus(1);
  e->add_gus(2);
  ASSERT_TRUE(pub->Publish(kPairingTopic, "r/0/0", first, 5).ok());
  Incoming got;
  receive_one(&got);
  const google::protobuf::Message* object = got.msg.get();
  std::vector<Incoming> back;
  back.push_back(std::move(got));
  sub->Recycle(&back);
  EXPECT_TRUE(back.empty());

  msg::PairingBroadcast second;
  second.set_run("r");
  second.set_agent(1);  // no step, no envs
  ASSERT_TRUE(pub->Publish(kPairingTopic, "r/0/1", second, 5).ok());
  receive_one(&got);
  EXPECT_EQ(got.msg.get(), object);
  const auto* b = static_cast<const msg::PairingBroadcast*>(got.msg.get());
  EXPECT_EQ(b->agent(), 1u);
  EXPECT_EQ(b->step(), 0u);
  EXPECT_EQ(b->envs_size(), 0);

  // The in-process transport's Recycle only clears.
  LocalHub hub;
  LocalTransport local(&hub);
  back.push_back(std::move(got));
  local.Recycle(&back);
  EXPECT_TRUE(back.empty());
}

// A writer tells its matched readers apart by their participants' endpoint
// names; a reader without one counts as "" (and not for any name).
TEST(BusTest, MatchedReadersByEndpointName) {
  BusOptions o = TestOptions("names");
  std::unique_ptr<DdsTransport> pub, a, b, anon;
  ASSERT_TRUE(DdsTransport::Open(o, &pub).ok());
  ASSERT_TRUE(pub->Advertise(kPairingTopic).ok());
  BusOptions oa = o, ob = o;
  oa.endpoint_name = "sim-a";
  ob.endpoint_name = "sim-b";
  ASSERT_TRUE(DdsTransport::Open(oa, &a).ok());
  ASSERT_TRUE(DdsTransport::Open(ob, &b).ok());
  ASSERT_TRUE(DdsTransport::Open(o, &anon).ok());
  ASSERT_TRUE(anon->Subscribe(kPairingTopic).ok());
  ASSERT_TRUE(a->Subscribe(kPairingTopic).ok());
  ASSERT_TRUE(pub->WaitMatched(kPairingTopic, 2, 10));
  const std::vector<std::string> group = {"sim-a", "sim-b"};
  // Two readers matched, but only one of the group's.
  EXPECT_EQ(pub->Matched(kPairingTopic), 2);
  EXPECT_EQ(pub->MatchedOf(kPairingTopic, group), 1);
  EXPECT_EQ(pub->MatchedOf(kPairingTopic, {"sim-b"}), 0);
  ASSERT_TRUE(b->Subscribe(kPairingTopic).ok());
  ASSERT_TRUE(pub->WaitMatched(kPairingTopic, 3, 10));
  EXPECT_EQ(pub->MatchedOf(kPairingTopic, group), 2);
  EXPECT_EQ(pub->MatchedOf(kPairingTopic, {}), 0);
  EXPECT_EQ(pub->MatchedOf(kMetricsTopic, group), 0);  // not advertised
  a.reset();  // its reader goes with it (in one process: at once)
  EXPECT_EQ(pub->MatchedOf(kPairingTopic, group), 1);
  BusOptions bad = o;
  bad.endpoint_name.assign(257, 'x');
  Status s = bad.Validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("endpoint_name"), std::string::npos);
}

// WaitForReaders counts only readers whose endpoint name has the prefix,
// waits for one that comes later, and says how many it had on a timeout.
TEST(BusTest, WaitForReadersCountsTheNamedOnesOnly) {
  BusOptions o = TestOptions("recorders");
  std::unique_ptr<DdsTransport> pub, anon, sim;
  ASSERT_TRUE(DdsTransport::Open(o, &pub).ok());
  ASSERT_TRUE(DdsTransport::Open(o, &anon).ok());
  BusOptions os = o;
  os.endpoint_name = "sim-a";
  ASSERT_TRUE(DdsTransport::Open(os, &sim).ok());
  ASSERT_TRUE(anon->Subscribe(kControlTopic).ok());
  ASSERT_TRUE(sim->Subscribe(kControlTopic).ok());
  ASSERT_TRUE(pub->Advertise(kControlTopic).ok());
  ASSERT_TRUE(pub->WaitMatched(kControlTopic, 2, 10));
  double t0 = Now();
  Status s =
      pub->WaitForReaders(kControlTopic, kRecorderEndpointPrefix, 1, 0.3);
  EXPECT_EQ(s.code(), Status::Code::kTimeout);
  EXPECT_GE(Now() - t0, 0.25);
  EXPECT_EQ(s.message(), "control: 0 of 1 'recorder/' readers matched");
  // A recorder that comes while the writer waits (the topic not advertised
  // before: WaitForReaders creates its writer).
  std::unique_ptr<DdsTransport> rec;
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    BusOptions orec = o;
    orec.endpoint_name = std::string(kRecorderEndpointPrefix) + "1";
    ASSERT_TRUE(DdsTransport::Open(orec, &rec).ok());
    ASSERT_TRUE(rec->Subscribe(kWeightsTopic).ok());
  });
  t0 = Now();
  s = pub->WaitForReaders(kWeightsTopic, kRecorderEndpointPrefix, 1, 10);
  const double waited = Now() - t0;
  later.join();
  EXPECT_TRUE(s.ok()) << s.message();
  EXPECT_GE(waited, 0.15);
  EXPECT_EQ(pub->Matched(kWeightsTopic), 1);
  s = pub->WaitForReaders(kWeightsTopic, kRecorderEndpointPrefix, 2, 0.1);
  EXPECT_EQ(s.message(), "weights: 1 of 2 'recorder/' readers matched");
  // In one process every subscriber is matched.
  LocalHub hub;
  LocalTransport local(&hub);
  EXPECT_TRUE(
      local.WaitForReaders(kWeightsTopic, kRecorderEndpointPrefix, 3, 0).ok());
}

// Drain: it names a topic not advertised, times out with no reader, and
// returns once a matched reader has acknowledged what was published.
TEST(BusTest, DrainWaitsForTheMatchedReadersToAcknowledge) {
  BusOptions o = TestOptions("drain");
  std::unique_ptr<DdsTransport> pub;
  ASSERT_TRUE(DdsTransport::Open(o, &pub).ok());
  EXPECT_EQ(pub->Drain(kMetricsTopic, 0.1).code(),
            Status::Code::kInvalidArgument);  // not advertised
  ASSERT_TRUE(pub->Advertise(kMetricsTopic).ok());
  auto publish = [&](int from, int to) {
    for (int i = from; i < to; ++i) {
      msg::Metric m;
      m.set_source("learner");
      m.set_name("iterations");
      m.set_step(i);
      m.set_value(i);
      ASSERT_TRUE(pub->Publish(kMetricsTopic, "learner/iterations", m, 1).ok());
    }
  };
  publish(0, 10);
  const double t0 = Now();
  EXPECT_EQ(pub->Drain(kMetricsTopic, 0.3).code(), Status::Code::kTimeout);
  EXPECT_GE(Now() - t0, 0.25);
  std::unique_ptr<DdsTransport> sub;
  ASSERT_TRUE(DdsTransport::Open(o, &sub).ok());
  ASSERT_TRUE(sub->Subscribe(kMetricsTopic).ok());
  ASSERT_TRUE(pub->WaitMatched(kMetricsTopic, 1, 10));
  publish(10, 200);
  ASSERT_TRUE(pub->Drain(kMetricsTopic, 10).ok());
  pub.reset();  // the writer is gone: what was acknowledged is delivered
  std::vector<Incoming> in;
  int64_t last = -1;
  const double deadline = Now() + 5;
  while (last < 199 && Now() < deadline) {
    in.clear();
    ASSERT_TRUE(sub->Receive(&in, 0.2).ok());
    for (const auto& m : in) {
      if (m.valid) last = static_cast<const msg::Metric&>(*m.msg).step();
    }
  }
  EXPECT_EQ(last, 199);
}

TEST(BusTest, TwoMegabytePayloadArrivesIntact) {
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("big"), &p).ok());
  Writer<msg::PolicyWeights> w;
  Reader<msg::PolicyWeights> r;
  ASSERT_TRUE(w.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(r.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 10));
  msg::PolicyWeights big = Weights(7, 0, 512 * 1024);  // 2 MiB of floats
  ASSERT_GT(big.ByteSizeLong(), 2u * 1024 * 1024);
  ASSERT_TRUE(w.Publish("test/0", big).ok());
  auto got = TakeValid(r, 1, 20);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].msg.checksum(), WeightsChecksum(got[0].msg));
  EXPECT_EQ(got[0].msg.tensors(0).data_size(), 512 * 1024);
  EXPECT_EQ(got[0].msg.SerializeAsString(), big.SerializeAsString());
}

TEST(BusTest, GarbageIsCountedAndIgnoredWhileValidSamplesFlow) {
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("garbage"), &p).ok());
  RawWriter raw;
  Writer<msg::PolicyWeights> good;
  Reader<msg::PolicyWeights> r;
  ASSERT_TRUE(raw.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(good.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(r.Open(p, kWeightsTopic).ok());
  ASSERT_TRUE(raw.WaitMatched(1, 10));
  ASSERT_TRUE(good.WaitMatched(1, 10));
  const std::string schema = "gamatr.msg.PolicyWeights";
  msg::PolicyWeights bad_sum = Weights(1, 0, 10);
  bad_sum.set_checksum(bad_sum.checksum() + 1);
  msg::PolicyWeights bad_shape = Weights(1, 0, 10);
  bad_shape.mutable_tensors(0)->set_shape(0, 11);
  bad_shape.set_checksum(WeightsChecksum(bad_shape));
  int sent_good = 0;
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(raw.Write("g/a" + std::to_string(i), schema, kSchemaVersion,
                          "\xff\xff\xff garbage", 5)
                    .ok());
    ASSERT_TRUE(raw.Write("g/b" + std::to_string(i), "gamatr.msg.Nope",
                          kSchemaVersion, "", 5)
                    .ok());
    ASSERT_TRUE(raw.Write("g/c" + std::to_string(i), schema, kSchemaVersion + 1,
                          Weights(1, 0, 4).SerializeAsString(), 5)
                    .ok());
    ASSERT_TRUE(raw.Write("g/d" + std::to_string(i), schema, kSchemaVersion,
                          bad_sum.SerializeAsString(), 5)
                    .ok());
    ASSERT_TRUE(raw.Write("g/e" + std::to_string(i), schema, kSchemaVersion,
                          bad_shape.SerializeAsString(), 5)
                    .ok());
    ASSERT_TRUE(
        good.Publish("ok/" + std::to_string(i), Weights(i, 0, 10)).ok());
    ++sent_good;
  }
  auto got = TakeValid(r, sent_good, 10);
  EXPECT_EQ(got.size(), static_cast<size_t>(sent_good));
  // Drain whatever else is queued.
  std::vector<Sample<msg::PolicyWeights>> rest;
  ASSERT_TRUE(r.Take(&rest, 0.5).ok());
  for (auto& s : rest) EXPECT_FALSE(s.valid) << s.key;
  const RejectCounts& rc = r.rejected();
  EXPECT_EQ(rc.bad_bytes, 5u);
  EXPECT_EQ(rc.bad_schema, 5u);
  EXPECT_EQ(rc.bad_version, 5u);
  EXPECT_EQ(rc.inconsistent, 10u);
}

TEST(BusTest, DifferentDomainsSeeNothingOfEachOther) {
  BusOptions a = TestOptions("iso", 0), b = TestOptions("iso", 1);
  b.topic_prefix = a.topic_prefix;  // same names, other domain
  ASSERT_NE(a.domain_id, b.domain_id);
  Participant pa, pb;
  ASSERT_TRUE(Participant::Open(a, &pa).ok());
  ASSERT_TRUE(Participant::Open(b, &pb).ok());
  Writer<msg::Metric> w;
  Reader<msg::Metric> r_other, r_same;
  ASSERT_TRUE(w.Open(pa, kMetricsTopic).ok());
  ASSERT_TRUE(r_other.Open(pb, kMetricsTopic).ok());
  ASSERT_TRUE(r_same.Open(pa, kMetricsTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 10));
  msg::Metric m;
  m.set_name("x");
  for (int i = 0; i < 5; ++i)
    ASSERT_TRUE(w.Publish("k" + std::to_string(i), m).ok());
  EXPECT_EQ(TakeValid(r_same, 5, 10).size(), 5u);
  EXPECT_TRUE(TakeValid(r_other, 1, 1.5).empty());
  EXPECT_EQ(r_other.Matched(), 0);
  EXPECT_EQ(w.Matched(), 1);
}

TEST(BusTest, KilledWriterIsReportedGoneWithinTheLease) {
  BusOptions o = TestOptions("lease");
  const double lease = 2.0;
  pid_t child =
      Spawn(ToolArgs(o, {"hello", "--role", "victim", "--lease", "2"}));
  Participant p;
  o.qos.liveliness_lease_s = lease;
  ASSERT_TRUE(Participant::Open(o, &p).ok());
  Reader<msg::Hello> r;
  ASSERT_TRUE(r.Open(p, kHelloTopic).ok());
  auto hello = TakeValid(r, 1, 20);
  ASSERT_EQ(hello.size(), 1u);
  const std::string key = hello[0].key;
  EXPECT_EQ(hello[0].msg.role(), "victim");
  EXPECT_EQ(r.Liveliness().alive, 1u);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  const double t0 = Now();
  waitpid(child, nullptr, 0);
  bool gone = false;
  double t_gone = 0;
  while (!gone && Now() - t0 < 15) {
    std::vector<Sample<msg::Hello>> got;
    ASSERT_TRUE(r.Take(&got, 0.1).ok());
    for (auto& s : got) {
      if (!s.valid && s.key == key && s.state != InstanceState::kAlive) {
        gone = true;
        t_gone = Now() - t0;
      }
    }
  }
  ASSERT_TRUE(gone);
  std::printf("writer reported gone %.2f s after SIGKILL (lease %.1f s)\n",
              t_gone, lease);
  EXPECT_LE(t_gone, lease + 0.5);
  // The liveliness status follows the instance state; it may land a moment
  // after the not-alive sample.
  EXPECT_TRUE(r.WaitAlive(0, 1.0)) << "alive " << r.Liveliness().alive;
}

TEST(BusTest, LoopbackDomainHoldsFortyProcesses) {
  BusOptions o = TestOptions("forty");
  constexpr int kProcs = 40;
  std::vector<pid_t> kids;
  for (int i = 0; i < kProcs; ++i) {
    kids.push_back(
        Spawn(ToolArgs(o, {"hello", "--role", "p" + std::to_string(i)})));
  }
  Participant p;
  ASSERT_TRUE(Participant::Open(o, &p).ok());  // the 41st participant
  Reader<msg::Hello> r;
  ASSERT_TRUE(r.Open(p, kHelloTopic).ok());
  std::set<std::string> roles;
  const double deadline = Now() + 60;
  while (roles.size() < kProcs && Now() < deadline) {
    std::vector<Sample<msg::Hello>> got;
    ASSERT_TRUE(r.Take(&got, 0.5).ok());
    for (auto& s : got) {
      if (s.valid) roles.insert(s.msg.role());
    }
  }
  for (pid_t k : kids) ::kill(k, SIGTERM);
  for (pid_t k : kids) waitpid(k, nullptr, 0);
  EXPECT_EQ(roles.size(), static_cast<size_t>(kProcs));
}

}  // namespace
}  // namespace gamatr::bus
