#include "common/csv_rows.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "common/paths.h"

namespace gamatr {
namespace {

std::string ReadAll(const std::string& path) {
  std::string s;
  EXPECT_TRUE(ReadFileToString(path, &s).ok()) << path;
  return s;
}

TEST(TrimCsvRowsTest, KeepsTheHeaderAndTheRowsThroughKeep) {
  const std::string path =
      testing::TempDir() + "/trim_" + std::to_string(::getpid()) + ".csv";
  {
    std::ofstream w(path, std::ios::trunc);
    w << "iteration,x\n1,10\n2,20\n3,30\n4,40\n";
  }
  std::string last;
  ASSERT_TRUE(TrimCsvRows(path, 2, &last).ok());
  EXPECT_EQ(ReadAll(path), "iteration,x\n1,10\n2,20\n");
  EXPECT_EQ(last, "2,20");
  // Nothing past keep: the file is unchanged.
  ASSERT_TRUE(TrimCsvRows(path, 5, &last).ok());
  EXPECT_EQ(ReadAll(path), "iteration,x\n1,10\n2,20\n");
  EXPECT_EQ(last, "2,20");
  ASSERT_TRUE(TrimCsvRows(path, 0, &last).ok());
  EXPECT_EQ(ReadAll(path), "iteration,x\n");
  EXPECT_EQ(last, "");
  std::remove(path.c_str());
  // A missing file stays missing.
  ASSERT_TRUE(TrimCsvRows(path, 3, nullptr).ok());
  EXPECT_FALSE(std::ifstream(path).good());
}

}  // namespace
}  // namespace gamatr
