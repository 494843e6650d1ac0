#include "config/config.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace gamatr::config {
namespace {

TEST(ConfigTest, ParsesSectionsAndScalars) {
  Config c;
  ASSERT_TRUE(ParseConfig("scenario: paper-3x9\nseed: 7\nenv:\n  T_max: 50\n"
                          "  B_total_Hz: 2e7\ntrain: {algo: ga-matr}\n",
                          "test", &c)
                  .ok());
  EXPECT_EQ(c.top["scenario"], "paper-3x9");
  EXPECT_EQ(c.top["seed"], "7");
  EXPECT_EQ(c.sections["env"]["T_max"], "50");
  EXPECT_EQ(c.sections["train"]["algo"], "ga-matr");
}

TEST(ConfigTest, RejectsUnknownTopLevelAndBadShapes) {
  Config c;
  Status s = ParseConfig("envv:\n  T_max: 5\n", "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("envv: unknown key"), std::string::npos);
  EXPECT_FALSE(ParseConfig("env: 5\n", "f", &c).ok());
  EXPECT_FALSE(ParseConfig("env:\n  T_max: [1, 2]\n", "f", &c).ok());
  s = ParseConfig("env: {T_max: 5\n", "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("f.yaml"), std::string::npos);
}

TEST(ConfigTest, SetFlags) {
  Config c;
  ASSERT_TRUE(ApplySetFlag("T_max=10", &c).ok());
  ASSERT_TRUE(ApplySetFlag("train.algo=ippo", &c).ok());
  ASSERT_TRUE(ApplySetFlag("scenario=paper-4x16", &c).ok());
  EXPECT_EQ(c.sections["env"]["T_max"], "10");
  EXPECT_EQ(c.sections["train"]["algo"], "ippo");
  EXPECT_EQ(c.top["scenario"], "paper-4x16");
  EXPECT_FALSE(ApplySetFlag("novalue", &c).ok());
  EXPECT_FALSE(ApplySetFlag("nosuch.key=1", &c).ok());
}

TEST(ConfigTest, MissingFileIsAnError) {
  Config c;
  Status s = LoadConfigFile("/nonexistent/gamatr.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/gamatr.yaml"), std::string::npos);
}

}  // namespace
}  // namespace gamatr::config
