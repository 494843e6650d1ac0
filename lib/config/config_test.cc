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

TEST(ConfigTest, RunFlagsBeatTheFileWhichBeatsTheDefaults) {
  const std::string path = testing::TempDir() + "/resolve_run.yaml";
  {
    std::ofstream f(path);
    f << "scenario: paper-3x9\nseed: 7\nenv: { T_max: 50 }\n";
  }
  RunFlags flags;
  ResolvedRun r;
  ASSERT_TRUE(ResolveRun(flags, &r).ok());
  EXPECT_EQ(r.scenario, "paper-2x8");
  EXPECT_EQ(r.seed, 1u);
  flags.config_path = path;
  ASSERT_TRUE(ResolveRun(flags, &r).ok());
  EXPECT_EQ(r.scenario, "paper-3x9");
  EXPECT_EQ(r.seed, 7u);
  EXPECT_EQ(r.config.sections["env"]["T_max"], "50");
  flags.sets = {"seed=9", "T_max=60"};  // a --set beats the file
  ASSERT_TRUE(ResolveRun(flags, &r).ok());
  EXPECT_EQ(r.seed, 9u);
  EXPECT_EQ(r.config.sections["env"]["T_max"], "60");
  flags.scenario = "paper-4x16";  // a flag beats both
  flags.seed_given = true;
  flags.seed = 3;
  ASSERT_TRUE(ResolveRun(flags, &r).ok());
  EXPECT_EQ(r.scenario, "paper-4x16");
  EXPECT_EQ(r.seed, 3u);
  flags = RunFlags{};
  flags.sets = {"seed=-4"};
  Status s = ResolveRun(flags, &r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("seed: expected a non-negative integer"),
            std::string::npos)
      << s.message();
}

TEST(ConfigTest, MissingFileIsAnError) {
  Config c;
  Status s = LoadConfigFile("/nonexistent/gamatr.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent/gamatr.yaml"), std::string::npos);
}

// config_fuzz found that a complex key ("? key") reached as<std::string>()
// and threw out of ParseConfig.
TEST(ConfigTest, ComplexKeysAreErrors) {
  Config c;
  Status s = ParseConfig("scenario: p\n?  lambda: 0.3\ntrain:\n  algo: x\n",
                         "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "f.yaml: a key must be a scalar");
  s = ParseConfig("env:\n  ? [1, 2]\n  : 3\n", "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "f.yaml: env: a key must be a scalar");
}

TEST(ConfigTest, DuplicateKeysAndEmptyFilesAreErrors) {
  Config c;
  Status s = ParseConfig("env:\n  T_max: 5\n  T_max: 6\n", "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "f.yaml: env.T_max: duplicate key");
  s = ParseConfig("seed: 1\nseed: 2\n", "f.yaml", &c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "f.yaml: seed: duplicate key");
  const std::string path = ::testing::TempDir() + "/gamatr-empty.yaml";
  std::ofstream(path) << "# only a comment\n";
  s = LoadConfigFile(path, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), path + ": empty config file");
  std::ofstream(path) << "env:\n";  // a section with no keys is not empty
  EXPECT_TRUE(LoadConfigFile(path, &c).ok());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace gamatr::config
