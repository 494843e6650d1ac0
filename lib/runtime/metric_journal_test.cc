#include "runtime/metric_journal.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

namespace gamatr::runtime {
namespace {

msg::Metric At(int64_t step, const std::string& name) {
  msg::Metric m;
  m.set_source("learner");
  m.set_name(name);
  m.set_step(step);
  m.set_value(static_cast<double>(step));
  return m;
}

TEST(MetricJournalTest, ReopenedItHoldsTheLastStepsAndDropsACutRecord) {
  const std::string path = testing::TempDir() + "/journal_" +
                           std::to_string(::getpid()) + ".metrics";
  std::filesystem::remove(path);
  {
    std::unique_ptr<MetricJournal> j;
    ASSERT_TRUE(MetricJournal::Open(path, 3, &j).ok());
    EXPECT_EQ(j->size(), 0u);
    for (int step = 1; step <= 5; ++step) {
      ASSERT_TRUE(j->Append("learner/a", At(step, "a")).ok());
      ASSERT_TRUE(j->Append("learner/iterations", At(step, "iterations")).ok());
    }
  }
  const auto whole = std::filesystem::file_size(path);
  {
    std::ofstream cut(path, std::ios::binary | std::ios::app);
    cut.write("\x09\x00\x00\x00learn", 9);  // a record a kill cut short
  }
  {
    std::unique_ptr<MetricJournal> j;
    ASSERT_TRUE(MetricJournal::Open(path, 3, &j).ok());
    EXPECT_EQ(std::filesystem::file_size(path), whole);
    ASSERT_EQ(j->size(), 6u);  // steps 3, 4, 5
    auto since = j->Since(3);
    ASSERT_EQ(since.size(), 4u);
    EXPECT_EQ(since[0]->key, "learner/a");
    EXPECT_EQ(since[0]->metric.step(), 4);
    EXPECT_EQ(since[3]->key, "learner/iterations");
    EXPECT_EQ(since[3]->metric.step(), 5);
    EXPECT_EQ(j->Since(5).size(), 0u);
    ASSERT_TRUE(j->Append("learner/a", At(6, "a")).ok());  // appends align
  }
  std::unique_ptr<MetricJournal> j;
  ASSERT_TRUE(MetricJournal::Open(path, 10, &j).ok());
  EXPECT_EQ(j->size(), 11u);
  EXPECT_EQ(j->Since(5).back()->metric.step(), 6);
  std::filesystem::remove(path);
}

// A full disk, as RLIMIT_FSIZE makes it: a write past `bytes` in any
// regular file fails (EFBIG, SIGXFSZ ignored) until the limit goes.
struct FileSizeLimit {
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler = std::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &old);
    rlimit r = old;
    r.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
  }
  rlimit old{};
  void (*old_handler)(int) = nullptr;
};

TEST(MetricJournalTest, AFailedAppendLeavesTheFileWholeForTheNext) {
  const std::string path = testing::TempDir() + "/journal_full_" +
                           std::to_string(::getpid()) + ".metrics";
  std::filesystem::remove(path);
  std::unique_ptr<MetricJournal> j;
  ASSERT_TRUE(MetricJournal::Open(path, 10, &j).ok());
  ASSERT_TRUE(j->Append("learner/a", At(1, "a")).ok());
  const auto whole = std::filesystem::file_size(path);
  msg::Metric big = At(2, "a");
  big.set_source(std::string(4096, 's'));
  {
    FileSizeLimit full(whole + 100);  // room for part of the record only
    const Status s = j->Append("learner/a", big);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("write failed"), std::string::npos)
        << s.message();
    EXPECT_EQ(std::filesystem::file_size(path), whole);
  }
  ASSERT_TRUE(j->Append("learner/a", At(3, "a")).ok());  // space is back
  j.reset();
  ASSERT_TRUE(MetricJournal::Open(path, 10, &j).ok());
  ASSERT_EQ(j->size(), 2u);
  EXPECT_EQ(j->Since(0)[1]->metric.step(), 3);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace gamatr::runtime
