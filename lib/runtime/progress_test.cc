#include "runtime/progress.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "common/paths.h"

namespace gamatr::runtime {
namespace {

std::string ReadAll(const std::string& path) {
  std::string s;
  EXPECT_TRUE(ReadFileToString(path, &s).ok()) << path;
  return s;
}

TEST(ProgressLogTest, WritesTheHeaderOnceAndAppendsAcrossRestarts) {
  const std::string path =
      testing::TempDir() + "/progress_" + std::to_string(::getpid()) + ".csv";
  std::remove(path.c_str());
  IterationReport r;
  r.iteration = 1;
  r.version = 1;
  r.groups = 2;
  r.sims = 4;
  r.samples_per_s = 1234.5;
  r.seconds = 1.5;
  r.collect_seconds = 1.25;
  r.env_steps = 80;
  r.mean_episode_reward = {10.5, 20.25};
  std::FILE* sink = std::tmpfile();
  {
    std::unique_ptr<ProgressLog> log;
    ASSERT_TRUE(ProgressLog::Open(path, 3, &log).ok());
    ASSERT_TRUE(log->Record(r, sink).ok());
  }
  {
    // A restarted learner appends to the same file, no second header.
    std::unique_ptr<ProgressLog> log;
    ASSERT_TRUE(ProgressLog::Open(path, 3, &log).ok());
    r.iteration = 2;
    r.version = 2;
    ASSERT_TRUE(log->Record(r, sink).ok());
  }
  EXPECT_EQ(ReadAll(path),
            "iteration,version,groups,sims,samples_per_s,seconds,"
            "collect_seconds,env_steps,reward_uav1,reward_uav2\n"
            "1,1,2,4,1234.5,1.500,1.2500,80,10.500,20.250\n"
            "2,2,2,4,1234.5,1.500,1.2500,80,10.500,20.250\n");
  std::rewind(sink);
  char line[256];
  ASSERT_NE(std::fgets(line, sizeof line, sink), nullptr);
  EXPECT_EQ(std::string(line).rfind("iter 1/3  version 1  groups 2  sims 4  "
                                    "samples/s 1234  reward 10.5 20.2  ETA ",
                                    0),
            0u)
      << line;
  std::fclose(sink);
  std::remove(path.c_str());
  std::unique_ptr<ProgressLog> bad;
  Status s = ProgressLog::Open("/nonexistent-dir/x.csv", 3, &bad);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent-dir/x.csv"), std::string::npos);
}

TEST(ProgressLogTest, AResumeDropsTheRowsItWritesAgain) {
  const std::string path = testing::TempDir() + "/progress_resume_" +
                           std::to_string(::getpid()) + ".csv";
  std::remove(path.c_str());
  IterationReport r;
  r.mean_episode_reward = {1.0};
  std::FILE* sink = std::tmpfile();
  {
    std::unique_ptr<ProgressLog> log;
    ASSERT_TRUE(ProgressLog::Open(path, 9, &log).ok());
    for (int i = 1; i <= 4; ++i) {
      r.iteration = r.version = i;
      ASSERT_TRUE(log->Record(r, sink).ok());
    }
  }
  {
    // Killed after row 4 and before its checkpoint: the resume redoes 3
    // and 4 (checkpoint at 2), with new values.
    std::unique_ptr<ProgressLog> log;
    ASSERT_TRUE(ProgressLog::Open(path, 9, &log).ok());
    r.groups = 7;
    for (int i = 3; i <= 5; ++i) {
      r.iteration = r.version = i;
      ASSERT_TRUE(log->Record(r, sink).ok());
    }
  }
  std::stringstream rows(ReadAll(path));
  std::string line, iterations, groups;
  std::getline(rows, line);
  while (std::getline(rows, line)) {
    iterations += line.substr(0, line.find(',')) + " ";
    groups += line.substr(line.find(',', line.find(',') + 1) + 1, 1) + " ";
  }
  EXPECT_EQ(iterations, "1 2 3 4 5 ");
  EXPECT_EQ(groups, "0 0 7 7 7 ");
  std::fclose(sink);
  std::remove(path.c_str());
}

// A primary and a standby open the same file at the start; the standby
// writes only after it took over, and the primary again after a later
// takeover of its own: every iteration once, one header.
TEST(ProgressLogTest, TwoLearnersTakingTurnsOnOneFileKeepEveryIterationOnce) {
  const std::string path = testing::TempDir() + "/progress_turns_" +
                           std::to_string(::getpid()) + ".csv";
  std::remove(path.c_str());
  IterationReport r;
  r.mean_episode_reward = {1.0};
  std::FILE* sink = std::tmpfile();
  std::unique_ptr<ProgressLog> primary, standby;
  ASSERT_TRUE(ProgressLog::Open(path, 20, &primary).ok());
  ASSERT_TRUE(ProgressLog::Open(path, 20, &standby).ok());
  auto rows = [&](ProgressLog* log, int from, int to, int groups) {
    r.groups = groups;
    for (int i = from; i <= to; ++i) {
      r.iteration = r.version = i;
      ASSERT_TRUE(log->Record(r, sink).ok());
    }
  };
  rows(primary.get(), 1, 5, 1);
  rows(standby.get(), 4, 8, 2);   // resumed at the checkpoint of 3
  rows(primary.get(), 8, 10, 3);  // back, resumed at 7
  std::stringstream in(ReadAll(path));
  std::string line, iterations, groups;
  int headers = 0;
  while (std::getline(in, line)) {
    if (line.rfind("iteration,", 0) == 0) {
      ++headers;
      continue;
    }
    iterations += line.substr(0, line.find(',')) + " ";
    groups += line.substr(line.find(',', line.find(',') + 1) + 1, 1) + " ";
  }
  EXPECT_EQ(headers, 1);
  EXPECT_EQ(iterations, "1 2 3 4 5 6 7 8 9 10 ");
  EXPECT_EQ(groups, "1 1 1 2 2 2 2 3 3 3 ");
  std::fclose(sink);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace gamatr::runtime
