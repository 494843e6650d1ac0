#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "bus/metrics.h"
#include "common/paths.h"
#include "monitor/import.h"
#include "monitor/live.h"
#include "monitor/recorder.h"
#include "monitor/views.h"

namespace gamatr::monitor {
namespace {

std::string TempDb(const std::string& name) {
  std::string p =
      "/tmp/gamatr_mon_" + std::to_string(::getpid()) + "_" + name + ".db";
  std::filesystem::remove(p);
  std::filesystem::remove(p + "-wal");
  std::filesystem::remove(p + "-shm");
  return p;
}

msg::Metric Learner(int64_t step, int uav, double v) {
  msg::Metric m;
  m.set_source("learner");
  m.set_name("mean_episode_reward");
  m.set_step(step);
  m.set_value(v);
  m.set_wall_time(1000 + step);
  (*m.mutable_labels())["run"] = "r1";
  (*m.mutable_labels())["algo"] = "ga-matr";
  (*m.mutable_labels())["scenario"] = "paper-2x8";
  (*m.mutable_labels())["uav"] = std::to_string(uav);
  return m;
}

msg::Metric SimEpisode(int64_t step, int env, int uav, double v) {
  msg::Metric m;
  m.set_source("sim/0/" + std::to_string(uav - 1));
  m.set_name("episode_reward");
  m.set_step(step);
  m.set_value(v);
  (*m.mutable_labels())["run"] = "r1";
  (*m.mutable_labels())["worker"] = "0";
  (*m.mutable_labels())["env"] = std::to_string(env);
  (*m.mutable_labels())["uav"] = std::to_string(uav);
  return m;
}

TEST(MonitorTest, RecorderRoundTripOnARealFile) {
  const std::string db = TempDb("rt");
  {
    Recorder r;
    ASSERT_TRUE(Recorder::Open(db, &r).ok());
    for (int s = 1; s <= 5; ++s)
      for (int u = 1; u <= 2; ++u)
        ASSERT_TRUE(r.RecordMetric(Learner(s, u, s * 10.0 + u)).ok());
    for (int e = 0; e < 3; ++e)
      ASSERT_TRUE(r.RecordMetric(SimEpisode(1, e, 1, 100 + e)).ok());
    msg::EpisodeTrace t;
    t.set_run("r1");
    t.set_num_gus(1);
    t.set_iteration(4);
    for (float v : {1.f, 2.f, 30.f, 3.f, 4.f, 30.f}) t.add_uav_xyz(v);
    for (float v : {5.f, 6.f, 7.f, 8.f}) t.add_gu_xy(v);
    t.add_pairing_start(0);
    ASSERT_TRUE(r.RecordTrace(t).ok());
  }
  Recorder r;
  ASSERT_TRUE(Recorder::Open(db, &r).ok());
  EXPECT_EQ(r.Count("metrics"), 13);
  EXPECT_EQ(r.Count("episodes"), 3);
  EXPECT_EQ(r.Count("runs"), 1);
  EXPECT_EQ(r.Count("traces"), 1);
  std::vector<Recorder::CurvePoint> c;
  ASSERT_TRUE(r.Curves(&c).ok());
  ASSERT_EQ(c.size(), 10u);
  EXPECT_EQ(c[0].algo, "ga-matr");
  EXPECT_EQ(c[0].uav, 1);
  EXPECT_DOUBLE_EQ(c[4].value, 51.0);
  std::vector<Recorder::EpisodeRow> e;
  ASSERT_TRUE(r.Episodes(&e).ok());
  ASSERT_EQ(e.size(), 3u);
  EXPECT_DOUBLE_EQ(e[2].reward, 102.0);
  std::string trace = TraceJson(r);
  EXPECT_NE(trace.find("\"start_owner\":[0]"), std::string::npos) << trace;
  EXPECT_TRUE(r.IntegrityCheck().ok());
}

// An episode metric whose worker, env or uav label is not a small integer
// (garbled traffic, another tool) is kept in the metrics table and names
// no episodes cell; it never throws.
TEST(MonitorTest, EpisodeLabelsThatAreNotIntegersFillNoCell) {
  const std::string db = TempDb("badlabel");
  Recorder r;
  ASSERT_TRUE(Recorder::Open(db, &r).ok());
  int step = 1;
  for (const char* key : {"worker", "env", "uav"}) {
    for (const char* v : {"99999999999999999999999", "x", "-3", "1e3", ""}) {
      msg::Metric m = SimEpisode(step++, 0, 1, 5);
      (*m.mutable_labels())[key] = v;
      EXPECT_NO_THROW(EXPECT_TRUE(r.RecordMetric(m).ok())) << key << "=" << v;
    }
  }
  ASSERT_TRUE(r.RecordMetric(SimEpisode(step, 1, 2, 5)).ok());
  EXPECT_EQ(r.Count("metrics"), step);
  // The env label empty is no episode metric either; only the last counts.
  EXPECT_EQ(r.Count("episodes"), 1);
}

TEST(MonitorTest, RestartedRecorderDoesNotDuplicate) {
  const std::string db = TempDb("dup");
  for (int pass = 0; pass < 3; ++pass) {  // three monitor lives, same history
    Recorder r;
    ASSERT_TRUE(Recorder::Open(db, &r).ok());
    for (int s = 1; s <= 4; ++s)
      ASSERT_TRUE(r.RecordMetric(Learner(s, 1, s)).ok());
    ASSERT_TRUE(r.RecordMetric(SimEpisode(2, 0, 1, 7)).ok());
    if (pass == 2) {
      ASSERT_TRUE(r.RecordMetric(Learner(5, 1, 5)).ok());  // new data appends
    }
  }
  Recorder r;
  ASSERT_TRUE(Recorder::Open(db, &r).ok());
  EXPECT_EQ(r.Count("metrics"), 6);
  EXPECT_EQ(r.Count("episodes"), 1);
}

// A batch is recorded as one transaction and, like single metrics, never
// twice; the episodes table fills from the sims' metrics in the batch, and
// the receipt holds the highest learner iteration committed.
TEST(MonitorTest, ABatchOfMetricsIsRecordedOnceInOneTransaction) {
  const std::string db = TempDb("batch");
  std::vector<msg::Metric> ms;
  for (int s = 1; s <= 300; ++s) ms.push_back(Learner(s, 1 + s % 2, s));
  for (int e = 0; e < 50; ++e) ms.push_back(SimEpisode(3, e, 1, e));
  for (int it : {7, 5, 9, 6}) {  // the receipt: 5-7 (8 is missing)
    msg::Metric m = Learner(it, 1, it);
    m.set_name("iterations");
    ms.push_back(m);
  }
  std::vector<const msg::Metric*> batch;
  for (const auto& m : ms) batch.push_back(&m);
  for (int pass = 0; pass < 2; ++pass) {
    Recorder r;
    ASSERT_TRUE(Recorder::Open(db, &r).ok());
    // A reopened database knows its receipt before anything arrives.
    EXPECT_EQ(r.recorded_iterations().empty(), pass == 0);
    ASSERT_TRUE(r.RecordMetrics(batch).ok());
    ASSERT_TRUE(r.RecordMetrics({}).ok());
    ASSERT_EQ(r.recorded_iterations().size(), 1u);
    EXPECT_EQ(r.recorded_iterations().at("r1"), 7);
  }
  Recorder r;
  ASSERT_TRUE(Recorder::Open(db, &r).ok());
  EXPECT_EQ(r.recorded_iterations().at("r1"), 7);
  msg::Metric eight = Learner(8, 1, 8);
  eight.set_name("iterations");
  ASSERT_TRUE(r.RecordMetric(eight).ok());  // the gap filled
  EXPECT_EQ(r.recorded_iterations().at("r1"), 9);
  EXPECT_EQ(r.Count("metrics"), 355);
  EXPECT_EQ(r.Count("episodes"), 50);
}

TEST(MonitorTest, PrometheusExpositionFollowsTheFormat) {
  LiveState s;
  for (int u = 1; u <= 2; ++u) s.OnMetric(Learner(3, u, 12.5 * u));
  msg::Metric m = Learner(3, 1, 4000);
  m.set_name("samples_per_s");
  (*m.mutable_labels())["run"] = "we\"ird\\run\nname";
  s.OnMetric(m);
  m.set_name("policy_version");
  m.set_value(3);
  s.OnMetric(m);
  m.set_name("iterations");
  s.OnMetric(m);
  msg::Hello h;
  h.set_role("sim");
  s.OnHello("sim-a", &h);
  s.OnHello("sim-b", &h);
  s.OnHello("sim-a", nullptr);
  s.SetRejected("metrics", "checksum", 2);
  msg::Metric learner_rejected;
  learner_rejected.set_source("learner");
  learner_rejected.set_name("rejected_messages");
  learner_rejected.set_value(5);
  (*learner_rejected.mutable_labels())["run"] = "we\"ird\\run\nname";
  (*learner_rejected.mutable_labels())["topic"] = "trajectory";
  (*learner_rejected.mutable_labels())["reason"] = "inconsistent";
  s.OnMetric(learner_rejected);
  msg::Metric restart;
  restart.set_source("launcher");
  restart.set_name("process_restarts");
  (*restart.mutable_labels())["process"] = "learner";
  restart.set_value(2);
  s.OnMetric(restart);
  msg::Metric step;  // a sim's lockstep step histogram
  step.set_source("sim/0/1");
  step.set_name("step_seconds");
  (*step.mutable_labels())["run"] = "r1";
  (*step.mutable_labels())["worker"] = "0";
  (*step.mutable_labels())["uav"] = "2";
  bus::metrics::Histogram steps("step_seconds");
  for (double v : {0.0002, 0.0008, 0.0009, 0.003, 5.0}) steps.Observe(v);
  steps.Fill(&step);
  s.OnMetric(step);
  const std::string text = s.Prometheus();
  std::istringstream in(text);
  std::string line;
  const std::regex sample(
      R"(^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([a-zA-Z_][a-zA-Z0-9_]*="([^"\\\n]|\\["\\n])*")(,[a-zA-Z_][a-zA-Z0-9_]*="([^"\\\n]|\\["\\n])*")*\})? [-+0-9.eE]+(inf|Inf|NaN)?$)");
  const std::regex help(R"(^# HELP [a-zA-Z_:][a-zA-Z0-9_:]* .+$)");
  const std::regex type(
      R"(^# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (gauge|counter|histogram)$)");
  std::set<std::string> typed;
  int samples = 0;
  while (std::getline(in, line)) {
    std::smatch mt;
    if (std::regex_match(line, mt, type)) {
      EXPECT_TRUE(typed.insert(mt[1]).second) << "TYPE twice: " << line;
      continue;
    }
    if (line.rfind("# HELP", 0) == 0) {
      EXPECT_TRUE(std::regex_match(line, help)) << line;
      continue;
    }
    ASSERT_TRUE(std::regex_match(line, mt, sample))
        << "bad sample line: " << line;
    std::string name = mt[1];
    const std::regex part("(_bucket|_sum|_count)$");
    EXPECT_TRUE(typed.count(name) ||
                typed.count(std::regex_replace(name, part, "")))
        << "sample before its TYPE: " << line;
    ++samples;
  }
  EXPECT_GE(samples, 6);
  EXPECT_NE(text.find("gamatr_mean_episode_reward{"), std::string::npos);
  EXPECT_NE(text.find("uav=\"2\"} 25"), std::string::npos);
  EXPECT_NE(text.find("run=\"we\\\"ird\\\\run\\nname\""), std::string::npos)
      << text;
  EXPECT_NE(text.find("gamatr_connected_sims 1\n"), std::string::npos);
  EXPECT_NE(text.find("gamatr_rejected_messages_total{process=\"monitor\","
                      "reason=\"checksum\",topic=\"metrics\"} 2\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("gamatr_rejected_messages_total{process=\"learner\","
                      "reason=\"inconsistent\",topic=\"trajectory\"} 5\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("gamatr_process_restarts_total{process=\"learner\"} 2\n"),
            std::string::npos)
      << text;
  // Cumulative buckets with le labels, the +Inf bucket equal to _count.
  EXPECT_NE(text.find("gamatr_step_seconds_bucket{run=\"r1\",uav=\"2\","
                      "worker=\"0\",le=\"0.001\"} 3\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("le=\"+Inf\"} 5\n"), std::string::npos) << text;
  EXPECT_NE(text.find("gamatr_step_seconds_count{run=\"r1\",uav=\"2\","
                      "worker=\"0\"} 5\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("# TYPE gamatr_step_seconds histogram"),
            std::string::npos);
}

TEST(MonitorTest, HistogramSamplesReplaceTheSeriesAndCountersRestart) {
  LiveState s;
  bus::metrics::Histogram h("update_seconds");
  msg::Metric m;
  m.set_source("learner");
  m.set_name("update_seconds");
  (*m.mutable_labels())["run"] = "r";
  h.Observe(0.3);
  h.Fill(&m);
  EXPECT_DOUBLE_EQ(m.value(), 0.3);
  s.OnMetric(m);
  h.Observe(0.7);
  h.Observe(0.9);
  h.Fill(&m);
  EXPECT_DOUBLE_EQ(m.value(), 0.8);  // the mean since the last sample
  s.OnMetric(m);
  s.OnMetric(m);  // the same sample again (a replayed history) counts once
  std::string text = s.Prometheus();
  EXPECT_NE(text.find("gamatr_update_seconds_count{algo=\"\",run=\"r\","
                      "scenario=\"\"} 3\n"),
            std::string::npos)
      << text;
  // A histogram of the wrong size is ignored.
  m.mutable_histogram()->add_counts(1);
  s.OnMetric(m);
  EXPECT_EQ(s.Prometheus(), text);
  // A total that goes down (its publisher restarted) restarts the counter.
  msg::Metric it;
  it.set_source("learner");
  it.set_name("iterations");
  (*it.mutable_labels())["run"] = "r";
  it.set_value(7);
  s.OnMetric(it);
  it.set_value(2);
  s.OnMetric(it);
  text = s.Prometheus();
  EXPECT_NE(text.find("gamatr_iterations_total{algo=\"\",run=\"r\","
                      "scenario=\"\"} 2\n"),
            std::string::npos)
      << text;
  EXPECT_THROW(bus::metrics::Histogram("iterations"), std::logic_error);
}

TEST(MonitorTest, GroupsAverageTheSeedsOfAnAlgorithmWithACi) {
  Recorder r;
  ASSERT_TRUE(Recorder::Open(TempDb("groups"), &r).ok());
  // Three runs of one group; the third stops after iteration 1.
  const double reward[3][2] = {{10, 20}, {12, 26}, {14, 0}};
  for (int run = 0; run < 3; ++run) {
    for (int it = 0; it < (run == 2 ? 1 : 2); ++it) {
      msg::Metric m = Learner(it, 1, reward[run][it]);
      (*m.mutable_labels())["run"] = "r" + std::to_string(run);
      ASSERT_TRUE(r.RecordMetric(m).ok());
    }
  }
  msg::Metric other = Learner(0, 1, 99);  // another algorithm: its own group
  (*other.mutable_labels())["run"] = "x";
  (*other.mutable_labels())["algo"] = "ippo";
  ASSERT_TRUE(r.RecordMetric(other).ok());
  const auto j = nlohmann::json::parse(GroupsJson(r));
  ASSERT_EQ(j.size(), 2u);
  const auto& g = j[0]["algo"] == "ga-matr" ? j[0] : j[1];
  EXPECT_EQ(g["scenario"], "paper-2x8");
  EXPECT_EQ(g["runs"].size(), 3u);
  ASSERT_EQ(g["points"].size(), 2u);
  // Iteration 0: 10, 12, 14: mean 12, s = 2, t(0.975, 2) = 4.303.
  const auto& p0 = g["points"][0];
  EXPECT_EQ(p0[0], 0);
  EXPECT_DOUBLE_EQ(p0[1].get<double>(), 12);
  EXPECT_NEAR(p0[2].get<double>(), 12 - 4.303 * 2 / std::sqrt(3.0), 1e-3);
  EXPECT_NEAR(p0[3].get<double>(), 12 + 4.303 * 2 / std::sqrt(3.0), 1e-3);
  EXPECT_EQ(p0[4], 3);
  const auto& p1 = g["points"][1];  // two runs reached iteration 1
  EXPECT_DOUBLE_EQ(p1[1].get<double>(), 23);
  EXPECT_EQ(p1[4], 2);
  EXPECT_EQ(g["curves"][2].size(), 1u);
  const auto& o = j[0]["algo"] == "ippo" ? j[0] : j[1];
  EXPECT_DOUBLE_EQ(o["points"][0][2].get<double>(), 99);  // one run: lo = mean
}

TEST(MonitorTest, TraceViewHasTheOwnerOfEveryGuAtEveryStep) {
  Recorder r;
  ASSERT_TRUE(Recorder::Open(TempDb("trace"), &r).ok());
  const int T = 3, N = 2;
  for (uint32_t a = 0; a < 2; ++a) {
    msg::EpisodeTrace t;
    t.set_run("r1");
    t.set_agent(a);
    t.set_iteration(5);
    t.set_num_gus(N);
    for (int i = 0; i < 3 * T; ++i) t.add_uav_xyz(static_cast<float>(i));
    for (int i = 0; i < 2 * T * N; ++i) t.add_gu_xy(static_cast<float>(i));
    // Agent 0 serves GU 0 at steps 0-1, agent 1 serves it at step 2 and
    // GU 1 at every step.
    const char pairing[2][T * N] = {{1, 0, 1, 0, 0, 0}, {0, 1, 0, 1, 1, 1}};
    t.set_pairing(std::string(pairing[a], T * N));
    ASSERT_TRUE(r.RecordTrace(t).ok());
  }
  const auto j = nlohmann::json::parse(TraceJson(r));
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["steps"], T);
  const auto& owner = j[0]["owner"];
  ASSERT_EQ(owner.size(), static_cast<size_t>(T));
  EXPECT_EQ(owner[0], nlohmann::json({0, 1}));
  EXPECT_EQ(owner[1], nlohmann::json({0, 1}));
  EXPECT_EQ(owner[2], nlohmann::json({1, 1}));
}

TEST(MonitorTest, ImportReadsAGridsTrainCsvsAndNamesBadCells) {
  namespace fs = std::filesystem;
  const fs::path grid =
      "/tmp/gamatr_mon_" + std::to_string(::getpid()) + "_grid";
  fs::remove_all(grid);
  auto write = [&](const std::string& rel, const std::string& text) {
    fs::create_directories((grid / rel).parent_path());
    std::ofstream(grid / rel) << text;
  };
  const std::string header = "iteration,env_steps,reward_uav1,reward_uav2\n";
  write("runs/paper-2x8/matr/s1/train.csv",
        header + "1,400,10,20\n2,800,11,21\n");
  write("runs/paper-2x8/matr/s2/train.csv", header + "1,400,12,22\n");
  write("runs/paper-2x8/greedy/s1/rollout.txt", "a built-in policy\n");
  write("runs/paper-2x8/matr/s1/episodes.csv",
        "iteration,episode,env,reward_uav1,reward_uav2\n"
        "2,0,0,100.5,7\n2,0,1,99.5,9\n");
  // Two steps of 2 UAVs and 3 GUs: GU 2 moves from UAV 2 to UAV 1.
  write("runs/paper-2x8/matr/s1/trace.csv",
        "step,kind,id,x,y,z,uav\n"
        "9,uav,1,1,2,10,1\n9,uav,2,-1,-2,12,2\n"
        "9,gu,1,5,5,0,1\n9,gu,2,6,6,0,2\n9,gu,3,7,7,0,2\n"
        "10,uav,1,1.5,2.5,10,1\n10,uav,2,-1.5,-2.5,12,2\n"
        "10,gu,1,5,5.5,0,1\n10,gu,2,6,6.5,0,1\n10,gu,3,7,7.5,0,2\n");
  Recorder r;
  ASSERT_TRUE(Recorder::Open(TempDb("import"), &r).ok());
  ImportStats st;
  ASSERT_TRUE(ImportGrid(grid.string(), &r, &st).ok());
  EXPECT_EQ(st.runs, 2);
  EXPECT_EQ(st.metrics, 6);
  ASSERT_TRUE(ImportGrid(grid.string(), &r, &st).ok());  // again: no dups
  EXPECT_EQ(r.Count("metrics"), 10);  // 6 curve points, 4 episode rewards
  const auto j = nlohmann::json::parse(GroupsJson(r));
  ASSERT_EQ(j.size(), 2u);  // matr UAV 1 and 2
  EXPECT_EQ(j[0]["algo"], "matr");
  EXPECT_EQ(j[0]["runs"],
            nlohmann::json({"paper-2x8/matr/s1", "paper-2x8/matr/s2"}));
  EXPECT_DOUBLE_EQ(j[0]["points"][0][1].get<double>(), 11);
  EXPECT_EQ(st.traces, 1);
  const auto tj = nlohmann::json::parse(TraceJson(r));
  ASSERT_EQ(tj.size(), 1u);
  EXPECT_EQ(tj[0]["run"], "paper-2x8/matr/s1");
  EXPECT_EQ(tj[0]["iteration"], 2);  // the run's last iteration
  EXPECT_EQ(tj[0]["steps"], 2);
  EXPECT_EQ(tj[0]["uavs"][1]["path"], nlohmann::json({{-1, -2}, {-1.5, -2.5}}));
  EXPECT_EQ(tj[0]["gus"][1], nlohmann::json({{6, 6}, {6, 6.5}}));
  EXPECT_EQ(tj[0]["start_owner"], nlohmann::json({0, 1, 1}));
  EXPECT_EQ(tj[0]["end_owner"], nlohmann::json({0, 0, 1}));
  EXPECT_EQ(tj[0]["owner"], nlohmann::json({{0, 1, 1}, {0, 0, 1}}));
  EXPECT_EQ(r.Count("traces"), 2);
  EXPECT_EQ(st.episodes, 4);
  const auto bj = nlohmann::json::parse(BoxJson(r));
  ASSERT_EQ(bj.size(), 2u);  // s1's UAV 1 and 2
  EXPECT_EQ(bj[0]["run"], "paper-2x8/matr/s1");
  EXPECT_EQ(bj[0]["algo"], "matr");
  EXPECT_EQ(bj[0]["rewards"], nlohmann::json({100.5, 99.5}));
  EXPECT_EQ(bj[1]["rewards"], nlohmann::json({7, 9}));

  write("runs/paper-2x8/matr/s2/episodes.csv",
        "iteration,episode,env,reward_uav1\n1,0,x,3\n");
  Status bad_episode = ImportGrid(grid.string(), &r, &st);
  EXPECT_NE(bad_episode.message().find("s2/episodes.csv:2: not an episode row"),
            std::string::npos)
      << bad_episode.message();
  fs::remove(grid / "runs/paper-2x8/matr/s2/episodes.csv");
  write("runs/paper-2x8/matr/s1/trace.csv",
        "step,kind,id,x,y,z,uav\n9,uav,1,1,2,10,1\n9,gu,1,5,5,0,3\n");
  Status bad = ImportGrid(grid.string(), &r, &st);
  EXPECT_NE(bad.message().find("s1/trace.csv"), std::string::npos)
      << bad.message();
  fs::remove(grid / "runs/paper-2x8/matr/s1/trace.csv");
  write("runs/paper-2x8/matr/s3/train.csv", header + "1,400,x,22\n");
  Status s = ImportGrid(grid.string(), &r, &st);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("s3/train.csv:2: reward_uav1 'x'"),
            std::string::npos)
      << s.message();
  write("runs/paper-2x8/matr/s3/train.csv", "it,reward_uav1\n1,2\n");
  s = ImportGrid(grid.string(), &r, &st);
  EXPECT_NE(s.message().find("no 'iteration' column"), std::string::npos)
      << s.message();
  s = ImportGrid((grid / "nope").string(), &r, &st);
  EXPECT_NE(s.message().find("--grid"), std::string::npos) << s.message();
  fs::remove_all(grid);
}

// A train.csv with iteration_episodes: each point carries the episodes its
// run had played by then (the column summed), the mean over the group's
// runs; a CSV without the column (an older grid) gives null; a bad cell
// is named.
TEST(MonitorTest, ImportedCurvesCarryTheEpisodesPlayed) {
  namespace fs = std::filesystem;
  const fs::path grid =
      "/tmp/gamatr_mon_" + std::to_string(::getpid()) + "_episodes";
  fs::remove_all(grid);
  auto write = [&](const std::string& rel, const std::string& text) {
    fs::create_directories((grid / rel).parent_path());
    std::ofstream(grid / rel) << text;
  };
  const std::string header =
      "iteration,env_steps,reward_uav1,iteration_episodes\n";
  write("runs/paper-2x8/hatrpo/s1/train.csv",
        header + "1,400,10,0.4\n2,800,11,0.4\n3,1200,12,0.4\n");
  write("runs/paper-2x8/hatrpo/s2/train.csv",
        header + "1,400,20,0.4\n2,800,21,0.4\n");
  write("runs/paper-2x8/ippo/s1/train.csv",
        "iteration,env_steps,reward_uav1\n1,400,5\n");
  Recorder r;
  ASSERT_TRUE(Recorder::Open(TempDb("episodes"), &r).ok());
  ImportStats st;
  ASSERT_TRUE(ImportGrid(grid.string(), &r, &st).ok());
  EXPECT_EQ(st.metrics, 11);  // 6 rewards, 5 iteration_episodes
  const auto j = nlohmann::json::parse(GroupsJson(r));
  ASSERT_EQ(j.size(), 2u);
  ASSERT_EQ(j[0]["algo"], "hatrpo");
  const auto& pts = j[0]["points"];
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_NEAR(pts[0][5].get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(pts[1][5].get<double>(), 0.8, 1e-12);
  EXPECT_NEAR(pts[2][5].get<double>(), 1.2, 1e-12);  // s1 alone
  EXPECT_NEAR(j[0]["curves"][1][1][2].get<double>(), 0.8, 1e-12);
  ASSERT_EQ(j[1]["algo"], "ippo");
  EXPECT_TRUE(j[1]["points"][0][5].is_null());
  EXPECT_TRUE(j[1]["curves"][0][0][2].is_null());
  write("runs/paper-2x8/hatrpo/s2/train.csv", header + "1,400,20,-1\n");
  const Status bad = ImportGrid(grid.string(), &r, &st);
  EXPECT_NE(bad.message().find("s2/train.csv:2: iteration_episodes '-1'"),
            std::string::npos)
      << bad.message();
  fs::remove_all(grid);
}

TEST(MonitorTest, FollowTextShowsUnseenValuesAsDashes) {
  LiveState s;
  s.OnMetric(Learner(3, 1, 1234.5));
  const std::string before = s.Text();
  EXPECT_NE(before.find("iterations -   policy version -   samples/s -"),
            std::string::npos)
      << before;
  EXPECT_EQ(before.find("-1"), std::string::npos) << before;
  msg::Metric m = Learner(3, 1, 7);
  m.set_name("iterations");
  s.OnMetric(m);
  const std::string after = s.Text();
  EXPECT_NE(after.find("iterations 7   policy version -"), std::string::npos)
      << after;
  EXPECT_NE(after.find("1234.5"), std::string::npos) << after;
}

TEST(MonitorTest, ReportWritesTableAndImages) {
  const std::string db = TempDb("report");
  Recorder r;
  ASSERT_TRUE(Recorder::Open(db, &r).ok());
  for (int s = 1; s <= 8; ++s)
    for (int u = 1; u <= 2; ++u)
      ASSERT_TRUE(r.RecordMetric(Learner(s, u, s * u)).ok());
  for (int e = 0; e < 6; ++e)
    ASSERT_TRUE(r.RecordMetric(SimEpisode(1, e, 1 + e % 2, 50 + e)).ok());
  msg::EpisodeTrace t;
  t.set_run("r1");
  t.set_num_gus(2);
  t.set_iteration(7);
  for (int s = 0; s < 5; ++s) {
    t.add_uav_xyz(10.f * s);
    t.add_uav_xyz(-5.f * s);
    t.add_uav_xyz(20.f);
    t.add_gu_xy(1.f * s);
    t.add_gu_xy(2.f);
    t.add_gu_xy(-3.f);
    t.add_gu_xy(4.f * s);
  }
  t.add_pairing_start(0);
  t.add_pairing_end(1);
  ASSERT_TRUE(r.RecordTrace(t).ok());
  const std::string out =
      "/tmp/gamatr_mon_report_" + std::to_string(::getpid());
  Status s = WriteReport(r, out);
  ASSERT_TRUE(s.ok()) << s.ToString();
  for (const char* f : {"table.md", "table.csv"}) {
    EXPECT_GT(std::filesystem::file_size(out + "/" + f), 30u) << f;
  }
  for (const char* f : {"curves.png", "boxplot.png", "trajectory.png"}) {
    EXPECT_GT(std::filesystem::file_size(out + "/" + f), 2000u) << f;
  }
  std::string table;
  ASSERT_TRUE(ReadFileToString(out + "/table.md", &table).ok());
  // Mean of the last 5 iterations (4..8): UAV 1 = 6, UAV 2 = 12.
  EXPECT_NE(table.find("| r1 | ga-matr | 6.000 | 12.000 |"), std::string::npos)
      << table;
  std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace gamatr::monitor
