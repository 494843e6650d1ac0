#include "runtime/epoch_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <thread>
#include <vector>

namespace gamatr::runtime {
namespace {

std::string TempPath(const std::string& name) {
  const std::string p = testing::TempDir() + "/" + name + "_" +
                        std::to_string(::getpid()) + ".epoch";
  std::filesystem::remove(p);
  return p;
}

TEST(EpochFileTest, ClaimsGrowAndRespectTheEpochsSeenElsewhere) {
  EpochFile f(TempPath("claims"));
  uint64_t e = 0;
  std::string holder;
  ASSERT_TRUE(f.Read(&e, &holder).ok());
  EXPECT_EQ(e, 0u);
  EXPECT_EQ(holder, "");
  ASSERT_TRUE(f.Claim(0, "learner-a", &e).ok());
  EXPECT_EQ(e, 1u);
  ASSERT_TRUE(f.Claim(0, "learner-b", &e).ok());
  EXPECT_EQ(e, 2u);
  // A sim reported epoch 7: the next claim is above it.
  ASSERT_TRUE(f.Claim(7, "learner-c", &e).ok());
  EXPECT_EQ(e, 8u);
  ASSERT_TRUE(f.Read(&e, &holder).ok());
  EXPECT_EQ(e, 8u);
  EXPECT_EQ(holder, "learner-c");
  EXPECT_EQ(std::filesystem::file_size(f.path()), 128u);
}

TEST(EpochFileTest, OnlyTheCurrentHolderRunsItsWrite) {
  EpochFile f(TempPath("current"));
  uint64_t a = 0, b = 0;
  ASSERT_TRUE(f.Claim(0, "learner-a", &a).ok());
  int runs = 0;
  bool current = false;
  auto write = [&] {
    ++runs;
    return Status::Ok();
  };
  ASSERT_TRUE(f.IfCurrent(a, "learner-a", write, &current).ok());
  EXPECT_TRUE(current);
  EXPECT_EQ(runs, 1);
  ASSERT_TRUE(f.Claim(0, "learner-b", &b).ok());
  ASSERT_TRUE(f.IfCurrent(a, "learner-a", write, &current).ok());
  EXPECT_FALSE(current);  // superseded: its checkpoint is not written
  EXPECT_EQ(runs, 1);
  // The same epoch number under another name is not current either.
  ASSERT_TRUE(f.IfCurrent(b, "learner-a", write, &current).ok());
  EXPECT_FALSE(current);
  ASSERT_TRUE(f.IfCurrent(b, "learner-b", write, &current).ok());
  EXPECT_TRUE(current);
  EXPECT_EQ(runs, 2);
  // The write's error is the call's.
  Status s = f.IfCurrent(
      b, "learner-b", [] { return Status::IoError("disk full"); }, &current);
  EXPECT_EQ(s.message(), "disk full");
}

TEST(EpochFileTest, ConcurrentClaimsGetDistinctEpochs) {
  EpochFile f(TempPath("race"));
  constexpr int kThreads = 8, kEach = 25;
  std::vector<std::vector<uint64_t>> got(kThreads);
  std::vector<std::thread> th;
  for (int i = 0; i < kThreads; ++i) {
    th.emplace_back([&, i] {
      for (int k = 0; k < kEach; ++k) {
        uint64_t e = 0;
        ASSERT_TRUE(f.Claim(0, "learner-" + std::to_string(i), &e).ok());
        got[i].push_back(e);
      }
    });
  }
  for (auto& t : th) t.join();
  std::set<uint64_t> all;
  for (const auto& g : got) all.insert(g.begin(), g.end());
  EXPECT_EQ(all.size(), static_cast<size_t>(kThreads * kEach));
  EXPECT_EQ(*all.rbegin(), static_cast<uint64_t>(kThreads * kEach));
}

TEST(EpochFileTest, AFileOfAnotherKindIsAnErrorNamingIt) {
  const std::string p = TempPath("bad");
  std::ofstream(p) << "not an epoch\n";
  EpochFile f(p);
  uint64_t e = 0;
  std::string holder;
  Status s = f.Read(&e, &holder);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(p), std::string::npos) << s.message();
  EXPECT_FALSE(f.Claim(0, "learner-a", &e).ok());
  bool current = true;
  EXPECT_FALSE(EpochFile(TempPath("missing"))
                   .IfCurrent(
                       1, "x", [] { return Status::Ok(); }, &current)
                   .ok());
}

}  // namespace
}  // namespace gamatr::runtime
