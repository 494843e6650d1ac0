#include "bus/bag_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "gamatr.pb.h"

namespace gamatr::bus {
namespace {
namespace fs = std::filesystem;

// Each test on its own domain and topic prefix.
BusOptions TestOptions(const std::string& name, int salt) {
  BusOptions o;
  o.domain_id = 1 + static_cast<uint32_t>((::getpid() * 11 + salt) % 200);
  o.topic_prefix = "b" + std::to_string(::getpid()) + "_" + name;
  return o;
}

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("gamatr_bag_io_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  fs::remove_all(dir / name);
  return (dir / name).string();
}

msg::Metric MetricOf(int i) {
  msg::Metric m;
  m.set_source("test");
  m.set_name("x");
  m.set_step(i);
  m.set_value(0.5 * i);
  return m;
}

// A recorder on a participant of its own, recording into a new bag file
// `file` of the test's directory.
struct Recording {
  Participant participant;
  std::string path;
  std::unique_ptr<BagRecorder> rec;
};
void StartRecording(const BusOptions& o, const std::string& file,
                    const RecordOptions& ro, Recording* r) {
  ASSERT_TRUE(Participant::Open(o, &r->participant).ok());
  r->path = TempPath(file);
  ASSERT_TRUE(BagRecorder::Start(r->participant, r->path, ro, &r->rec).ok());
}

// Receives from `r` until `want` valid samples or the timeout.
std::vector<RawSample> TakeRaw(RawReader& r, size_t want, double timeout_s) {
  std::vector<RawSample> got, all;
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration<double>(timeout_s);
  while (got.size() < want && std::chrono::steady_clock::now() < until) {
    all.clear();
    EXPECT_TRUE(r.Take(&all, 0.2).ok());
    for (auto& s : all)
      if (s.valid) got.push_back(std::move(s));
  }
  return got;
}

// A recorder that falls behind still records every sample of a keep-last
// topic: 100 control samples of one key (the class keeps 1 per key) are
// written before the recorder takes any.
TEST(BagIoTest, ARecorderThatFallsBehindKeepsEveryLatchedSample) {
  const BusOptions o = TestOptions("behind", 3);
  RecordOptions ro;
  ro.topics = {kControlTopic};
  Recording recording;
  ASSERT_NO_FATAL_FAILURE(StartRecording(o, "behind.bag", ro, &recording));
  BagRecorder* rec = recording.rec.get();
  Participant wp;
  ASSERT_TRUE(Participant::Open(o, &wp).ok());
  Writer<msg::Control> w;
  ASSERT_TRUE(w.Open(wp, kControlTopic).ok());
  ASSERT_TRUE(w.WaitMatched(1, 10));
  constexpr int kSamples = 100;
  for (int i = 0; i < kSamples; ++i) {
    msg::Control c;
    c.set_kind(msg::Control::START_ITERATION);
    c.set_iteration(i);
    ASSERT_TRUE(w.Publish("run/start", c).ok());
  }
  ASSERT_TRUE(w.raw().WaitForAcks(10).ok());  // all in the recorder's cache
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (rec->counts().at(kControlTopic).samples < kSamples &&
         std::chrono::steady_clock::now() < until)
    ASSERT_TRUE(rec->Poll(0.2).ok());
  ASSERT_TRUE(rec->Close().ok());
  EXPECT_EQ(rec->counts().at(kControlTopic).samples, kSamples);
}

TEST(BagIoTest, RecordsEverySampleOfEveryWriterAndPlaysThemBack) {
  const BusOptions o = TestOptions("rec", 1);
  RecordOptions ro;
  ro.topics = {kMetricsTopic, kTrajectoryTopic};
  ro.bag.zstd_level = 3;
  ro.metadata["note"] = "test";
  Recording recording;
  ASSERT_NO_FATAL_FAILURE(StartRecording(o, "rec.bag", ro, &recording));
  BagRecorder* rec = recording.rec.get();
  const std::string& path = recording.path;

  // Two writers of metrics (different keys), one of trajectories.
  Participant wp;
  ASSERT_TRUE(Participant::Open(o, &wp).ok());
  Writer<msg::Metric> m1, m2;
  Writer<msg::TrajectorySegment> tr;
  ASSERT_TRUE(m1.Open(wp, kMetricsTopic).ok());
  ASSERT_TRUE(m2.Open(wp, kMetricsTopic).ok());
  ASSERT_TRUE(tr.Open(wp, kTrajectoryTopic).ok());
  ASSERT_TRUE(m1.WaitMatched(1, 10));
  ASSERT_TRUE(m2.WaitMatched(1, 10));
  ASSERT_TRUE(tr.WaitMatched(1, 10));
  constexpr int kMetrics = 300, kTrajectories = 200;
  std::thread writer([&] {
    for (int i = 0; i < kMetrics; ++i) {
      ASSERT_TRUE((i % 2 ? m1 : m2)
                      .Publish(i % 2 ? "a/" + std::to_string(i % 7)
                                     : "b/" + std::to_string(i % 5),
                               MetricOf(i))
                      .ok());
    }
    for (int i = 0; i < kTrajectories; ++i) {
      msg::TrajectorySegment t;
      t.set_run("r");
      t.set_iteration(i);
      for (int j = 0; j < 200; ++j) t.add_reward(static_cast<float>(j % 9));
      ASSERT_TRUE(tr.Publish("w0", t).ok());
    }
  });
  int64_t samples = 0;
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (samples < kMetrics + kTrajectories &&
         std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE(rec->Poll(0.2).ok());
    samples = rec->counts().at(kMetricsTopic).samples +
              rec->counts().at(kTrajectoryTopic).samples;
  }
  writer.join();
  ASSERT_TRUE(rec->Close().ok());
  EXPECT_EQ(rec->counts().at(kMetricsTopic).samples, kMetrics);
  EXPECT_EQ(rec->counts().at(kTrajectoryTopic).samples, kTrajectories);

  std::unique_ptr<BagReader> bag;
  ASSERT_TRUE(BagReader::Open(path, &bag).ok());
  EXPECT_EQ(bag->metadata().at("note"), "test");
  EXPECT_EQ(bag->metadata().at("prefix"), o.topic_prefix);
  std::vector<BagMessage> rows;
  BagReadStats st;
  ASSERT_TRUE(bag->ForEach(
                     {},
                     [&](const BagMessage& m) {
                       if (m.state == InstanceState::kAlive) rows.push_back(m);
                       return true;
                     },
                     &st)
                  .ok());
  ASSERT_EQ(rows.size(), static_cast<size_t>(kMetrics + kTrajectories));
  std::set<uint64_t> metric_writers;
  for (const auto& r : rows)
    if (r.topic == kMetricsTopic) metric_writers.insert(r.writer);
  EXPECT_EQ(metric_writers.size(), 2u);
  // Each instance's samples in the order written (a take returns the
  // samples of one instance together, so instances interleave by take).
  std::map<std::pair<uint64_t, std::string>, int64_t> last_step;
  std::set<int64_t> steps;
  for (const auto& r : rows) {
    if (r.topic != kMetricsTopic) continue;
    msg::Metric m;
    ASSERT_TRUE(m.ParseFromString(r.payload));
    auto [it, fresh] = last_step.emplace(std::make_pair(r.writer, r.key), -1);
    EXPECT_GT(m.step(), it->second) << r.key;
    it->second = m.step();
    steps.insert(m.step());
  }
  EXPECT_EQ(steps.size(), static_cast<size_t>(kMetrics));

  // Played back on another domain and prefix: the same envelopes arrive.
  const BusOptions po = TestOptions("play", 2);
  Participant pp, qp;
  ASSERT_TRUE(Participant::Open(po, &pp).ok());
  ASSERT_TRUE(Participant::Open(po, &qp).ok());
  RawReader in_m, in_t;
  ASSERT_TRUE(in_m.Open(qp, kMetricsTopic).ok());
  ASSERT_TRUE(in_t.Open(qp, kTrajectoryTopic).ok());
  PlayOptions pl;
  pl.rate = 0;
  pl.wait_readers = 1;
  PlayStats ps;
  std::vector<RawSample> got_m, got_t;
  std::thread reader([&] {
    got_m = TakeRaw(in_m, kMetrics, 30);
    got_t = TakeRaw(in_t, kTrajectories, 30);
  });
  ASSERT_TRUE(PlayBag(pp, *bag, pl, nullptr, &ps).ok());
  reader.join();
  EXPECT_EQ(ps.published[kMetricsTopic].samples, kMetrics);
  EXPECT_EQ(ps.published[kTrajectoryTopic].samples, kTrajectories);
  ASSERT_EQ(got_m.size(), static_cast<size_t>(kMetrics));
  ASSERT_EQ(got_t.size(), static_cast<size_t>(kTrajectories));
  std::map<std::string, std::vector<const BagMessage*>> by_topic;
  for (const auto& r : rows) by_topic[r.topic].push_back(&r);
  // Each recorded writer's instances arrive from one writer, in order.
  std::map<std::pair<uint64_t, std::string>, std::vector<std::string>> sent,
      received;
  for (const auto* r : by_topic[kMetricsTopic])
    sent[{r->writer, r->key}].push_back(r->payload);
  std::set<uint64_t> play_writers;
  for (const auto& s : got_m) {
    play_writers.insert(s.publication);
    received[{s.publication, s.key}].push_back(s.payload);
  }
  EXPECT_EQ(play_writers.size(), 2u);
  std::multiset<std::vector<std::string>> a, b;
  for (auto& [w, v] : sent) a.insert(v);
  for (auto& [w, v] : received) b.insert(v);
  EXPECT_EQ(a, b);
  for (size_t i = 0; i < got_t.size(); ++i) {
    EXPECT_EQ(got_t[i].payload, by_topic[kTrajectoryTopic][i]->payload);
    EXPECT_EQ(got_t[i].hash, by_topic[kTrajectoryTopic][i]->hash);
    EXPECT_EQ(got_t[i].schema, by_topic[kTrajectoryTopic][i]->schema);
  }
}

TEST(BagIoTest, PlayHoldsTheRecordedTiming) {
  const std::string path = TempPath("timing.bag");
  std::vector<BagTopic> topics(1);
  ASSERT_TRUE(TopicForBag(kMetricsTopic, &topics[0]).ok());
  std::unique_ptr<BagWriter> w;
  ASSERT_TRUE(BagWriter::Create(path, BagOptions{}, topics, {}, &w).ok());
  // 100 rows 5 ms apart.
  for (int i = 0; i < 100; ++i) {
    BagMessage m;
    m.topic = kMetricsTopic;
    m.recv_ns = 5000000LL * i;
    m.writer = 1;
    m.key = "k";
    m.schema = "gamatr.msg.Metric";
    m.version = kSchemaVersion;
    m.payload = MetricOf(i).SerializeAsString();
    m.hash = PayloadHash(m.payload.data(), m.payload.size());
    ASSERT_TRUE(w->Write(m).ok());
  }
  ASSERT_TRUE(w->Close().ok());
  std::unique_ptr<BagReader> bag;
  ASSERT_TRUE(BagReader::Open(path, &bag).ok());
  Participant p;
  ASSERT_TRUE(Participant::Open(TestOptions("timing", 3), &p).ok());
  PlayOptions pl;
  pl.rate = 2.0;
  pl.drain_timeout_s = 0.5;
  PlayStats ps;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(PlayBag(p, *bag, pl, nullptr, &ps).ok());
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  EXPECT_EQ(ps.published[kMetricsTopic].samples, 100);
  // 99 gaps of 2.5 ms at rate 2.
  EXPECT_GE(s, 0.2475);
  EXPECT_GT(ps.timing_error_p99_ns, 0);
}

}  // namespace
}  // namespace gamatr::bus
