#include "common/paths.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

namespace gamatr {
namespace {

std::string TempPath(const std::string& name) {
  return testing::TempDir() + "/paths_" + std::to_string(::getpid()) + "_" +
         name;
}

TEST(ReadFileToStringTest, ReadsEveryByte) {
  const std::string path = TempPath("bytes");
  const std::string bytes("a\0b\nc\r\n", 7);
  std::ofstream(path, std::ios::binary) << bytes;
  std::string got = "old";
  ASSERT_TRUE(ReadFileToString(path, &got).ok());
  EXPECT_EQ(got, bytes);
  std::ofstream(path, std::ios::binary | std::ios::trunc);
  ASSERT_TRUE(ReadFileToString(path, &got).ok());
  EXPECT_EQ(got, "");
  ::unlink(path.c_str());
}

TEST(ReadFileToStringTest, NamesAMissingFile) {
  const std::string path = TempPath("missing");
  std::string got = "kept";
  Status s = ReadFileToString(path, &got);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  EXPECT_EQ(got, "kept");
}

TEST(CheckFileTest, NameTheFieldAndThePath) {
  const std::string dir = TempPath("no_such_dir");
  Status w = CheckWritableFile("--out", dir + "/x.csv");
  EXPECT_NE(w.message().find("--out"), std::string::npos) << w.message();
  EXPECT_NE(w.message().find("does not exist"), std::string::npos);
  Status r = CheckReadableFile("--config", dir + "/x.yaml");
  EXPECT_NE(r.message().find("--config"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("no such file"), std::string::npos);
  const std::string empty = TempPath("empty");
  std::ofstream(empty).flush();
  EXPECT_NE(CheckReadableFile("--config", empty).message().find("is empty"),
            std::string::npos);
  EXPECT_TRUE(CheckWritableFile("--out", empty).ok());
  ::unlink(empty.c_str());
}

}  // namespace
}  // namespace gamatr
