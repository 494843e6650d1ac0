#include "monitor/service.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include "bus/metrics.h"
#include "bus/topics.h"
#include "common/clock.h"

namespace gamatr::monitor {
namespace {

namespace mt = bus::metrics;

std::string TempDb(const std::string& name) {
  const std::string p = (std::filesystem::temp_directory_path() /
                         ("gamatr_service_test_" + name + ".db"))
                            .string();
  for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(p + ext);
  return p;
}

msg::Metric Iterations(int64_t i) {
  msg::Metric m;
  m.set_source(mt::kLearner);
  m.set_name(mt::kIterations);
  m.set_step(i);
  m.set_value(static_cast<double>(i));
  m.set_wall_time(1000 + i);
  (*m.mutable_labels())[mt::label::kRun] = "r1";
  return m;
}

msg::Metric Reward(int64_t i) {
  msg::Metric m = Iterations(i);
  m.set_name(mt::kMeanEpisodeReward);
  m.set_value(100.0 + i);
  (*m.mutable_labels())[mt::label::kUav] = "1";
  return m;
}

// The monitor's receipt for run r1, waiting up to 10 s for it to reach
// `want`; -1 if none came.
int64_t WaitReceipt(bus::Transport* t, int64_t want) {
  int64_t got = -1;
  const double until = MonotonicSeconds() + 10;
  while (got < want && MonotonicSeconds() < until) {
    std::vector<bus::Incoming> in;
    EXPECT_TRUE(t->Receive(&in, 0.1).ok());
    for (auto& m : in) {
      if (!m.valid) continue;
      const auto& h = static_cast<const msg::Hello&>(*m.msg);
      auto it = h.monitor().recorded_iterations().find("r1");
      if (h.role() == "monitor" &&
          it != h.monitor().recorded_iterations().end())
        got = it->second;
    }
  }
  return got;
}

TEST(MonitorServiceTest, RecordsServesItsViewsAndReportsWhatItCommitted) {
  bus::LocalHub hub;
  bus::LocalTransport mon_t(&hub), pub(&hub);
  ASSERT_TRUE(pub.Subscribe(bus::kHelloTopic).ok());
  MonitorServiceOptions o;
  o.db = TempDb("records");
  o.http_port = 0;
  o.drain_s = 5;
  o.assets["/"] = {"text/html; charset=utf-8", "<html>dashboard</html>"};
  MonitorService service(o, &mon_t);
  ASSERT_TRUE(service.Open().ok());
  EXPECT_GT(service.http_port(), 0);
  std::atomic<bool> stop{false};
  Status run;
  std::thread th([&] { run = service.Run(stop); });

  for (int64_t i = 1; i <= 3; ++i) {
    ASSERT_TRUE(
        pub.Publish(bus::kMetricsTopic, "learner/reward", Reward(i), 1).ok());
    ASSERT_TRUE(
        pub.Publish(bus::kMetricsTopic, "learner/iterations", Iterations(i), 1)
            .ok());
  }
  msg::EpisodeTrace trace;
  trace.set_run("r1");
  trace.set_num_gus(1);
  trace.set_iteration(3);
  for (float v : {0.f, 0.f, 50.f}) trace.add_uav_xyz(v);
  for (float v : {1.f, 2.f}) trace.add_gu_xy(v);
  ASSERT_TRUE(pub.Publish(bus::kTraceTopic, "r1/0/0", trace, 1).ok());
  // The receipt covers the three iterations once they are committed.
  EXPECT_EQ(WaitReceipt(&pub, 3), 3);

  EXPECT_EQ(service.Serve("/").body, "<html>dashboard</html>");
  EXPECT_EQ(service.Serve("/").content_type, "text/html; charset=utf-8");
  EXPECT_EQ(service.Serve("/no/such/path").status, 404);
  const HttpResponse prom = service.Serve("/metrics");
  EXPECT_EQ(prom.status, 200);
  EXPECT_NE(prom.body.find("gamatr_"), std::string::npos) << prom.body;
  const HttpResponse curves = service.Serve("/api/curves");
  EXPECT_EQ(curves.content_type, "application/json");
  EXPECT_NE(curves.body.find("103"), std::string::npos) << curves.body;
  // A view is cached until the next batch, then recomputed.
  EXPECT_EQ(service.Serve("/api/curves").body, curves.body);

  // What is published just before the stop is recorded by the drain.
  ASSERT_TRUE(
      pub.Publish(bus::kMetricsTopic, "learner/reward", Reward(4), 1).ok());
  stop = true;
  th.join();
  ASSERT_TRUE(run.ok()) << run.message();
  Recorder rec;
  ASSERT_TRUE(Recorder::Open(o.db, &rec).ok());
  EXPECT_EQ(rec.Count("metrics"), 7);
  EXPECT_EQ(rec.Count("traces"), 1);
}

// A metrics sample as the transport delivers it.
bus::Incoming Delivered(const msg::Metric& m) {
  bus::Incoming in;
  in.topic = bus::kMetricsTopic;
  in.key = m.source() + "/" + m.name();
  in.msg = std::make_unique<msg::Metric>(m);
  return in;
}

// While the database cannot grow (RLIMIT_FSIZE, as a full disk), a batch
// stays in the feed's backlog and the receipt does not move; once it can,
// the next Take writes the backlog, in order, once. Past its bound the
// oldest records are dropped and counted.
TEST(MonitorServiceTest, AFullDiskKeepsTheRecordsAndWritesThemLater) {
  const std::string db = TempDb("full");
  LiveState live;
  Recorder rec;
  ASSERT_TRUE(Recorder::Open(db, &rec).ok());
  bus::LocalHub hub;
  bus::LocalTransport t(&hub);
  MonitorFeed feed(&live, &rec, 100000);
  std::vector<bus::Incoming> in;
  in.push_back(Delivered(Iterations(1)));
  ASSERT_TRUE(feed.Take(&in, t).ok());
  ASSERT_EQ(rec.recorded_iterations().at("r1"), 1);
  in.clear();
  for (int64_t i = 2; i <= 3001; ++i) {
    msg::Metric m = Reward(i);
    (*m.mutable_labels())["padding"] = std::string(300, 'p');
    in.push_back(Delivered(m));
    in.push_back(Delivered(Iterations(i)));
  }
  {
    auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit old{};
    ::getrlimit(RLIMIT_FSIZE, &old);
    rlimit full = old;
    full.rlim_cur = 0;  // no file may grow
    ::setrlimit(RLIMIT_FSIZE, &full);
    ASSERT_TRUE(feed.Take(&in, t).ok());
    std::vector<bus::Incoming> none;
    ASSERT_TRUE(feed.Take(&none, t).ok());  // still full: kept
    // A bound of 10: a failing write keeps the newest 10 of 2 x 3000.
    LiveState small_live;
    MonitorFeed small(&small_live, &rec, 10);
    std::vector<bus::Incoming> batch;
    for (int64_t i = 2; i <= 3001; ++i) {
      msg::Metric m = Reward(i);
      (*m.mutable_labels())["padding"] = std::string(300, 'p');
      batch.push_back(Delivered(m));
      batch.push_back(Delivered(Iterations(i)));
    }
    ASSERT_TRUE(small.Take(&batch, t).ok());
    EXPECT_EQ(small.backlog(), 10u);
    EXPECT_EQ(small.dropped(), 5990);
    ::setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
  }
  EXPECT_EQ(feed.backlog(), 6000u);
  EXPECT_EQ(rec.Count("metrics"), 1);
  EXPECT_EQ(rec.recorded_iterations().at("r1"), 1);
  EXPECT_NE(live.Prometheus().find("gamatr_monitor_unwritten_records 6000"),
            std::string::npos);
  std::vector<bus::Incoming> more;
  more.push_back(Delivered(Iterations(3002)));
  ASSERT_TRUE(feed.Take(&more, t).ok());  // space is back
  EXPECT_EQ(feed.backlog(), 0u);
  EXPECT_EQ(rec.Count("metrics"), 6002);
  EXPECT_EQ(rec.recorded_iterations().at("r1"), 3002);
  EXPECT_EQ(feed.dropped(), 0);
}

TEST(MonitorServiceTest, NamesTheBadOption) {
  bus::LocalHub hub;
  bus::LocalTransport t(&hub);
  MonitorServiceOptions o;
  o.db = "";
  Status s = MonitorService(o, &t).Open();
  EXPECT_NE(s.message().find("db"), std::string::npos) << s.message();
  o.db = TempDb("bad");
  o.http_port = 70000;
  s = MonitorService(o, &t).Open();
  EXPECT_NE(s.message().find("http_port"), std::string::npos) << s.message();
  o.http_port = 0;
  o.drain_s = -1;
  s = MonitorService(o, &t).Open();
  EXPECT_NE(s.message().find("drain"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace gamatr::monitor
