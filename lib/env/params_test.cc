#include "env/params.h"

#include <gtest/gtest.h>

namespace gamatr::env {
namespace {

Status Make(const std::string& preset, std::map<std::string, std::string> kv) {
  EnvParams p;
  return MakeParams(preset, kv, &p);
}

void ExpectError(const Status& s, const std::string& field) {
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message().rfind(field + ":", 0), 0u) << s.message();
}

TEST(ParamsTest, PresetsSetMAndN) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-2x8", {}, &p).ok());
  EXPECT_EQ(p.M, 2);
  EXPECT_EQ(p.N, 8);
  ASSERT_TRUE(MakeParams("paper-3x9", {}, &p).ok());
  EXPECT_EQ(p.M, 3);
  EXPECT_EQ(p.N, 9);
  ASSERT_TRUE(MakeParams("paper-4x16", {}, &p).ok());
  EXPECT_EQ(p.M, 4);
  EXPECT_EQ(p.N, 16);
}

TEST(ParamsTest, SpecDefaults) {
  EnvParams p;
  EXPECT_DOUBLE_EQ(p.P_total_dBm, 10.0);
  EXPECT_NEAR(p.PTotalW(), 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(p.B_total_Hz, 30e6);
  EXPECT_DOUBLE_EQ(p.f_c, 2e9);
  EXPECT_DOUBLE_EQ(p.n0, 1e-17);
  EXPECT_DOUBLE_EQ(p.b_min_Hz, 1e5);
  EXPECT_DOUBLE_EQ(p.p_min_frac, 0.01);
  EXPECT_EQ(p.T_max, 1000);
  EXPECT_EQ(p.SubSteps(), 10);
  EXPECT_TRUE(p.Validate().ok());
}

TEST(ParamsTest, OverridesApply) {
  EnvParams p;
  ASSERT_TRUE(MakeParams("paper-2x8",
                         {{"M", "3"},
                          {"N", "5"},
                          {"B_total_Hz", "1e6"},
                          {"random_order", "true"}},
                         &p)
                  .ok());
  EXPECT_EQ(p.M, 3);
  EXPECT_EQ(p.N, 5);
  EXPECT_DOUBLE_EQ(p.B_total_Hz, 1e6);
  EXPECT_TRUE(p.random_order);
}

TEST(ParamsTest, AnyMLessOrEqualNIsAccepted) {
  EXPECT_TRUE(Make("paper-2x8", {{"M", "1"}, {"N", "1"}}).ok());
  EXPECT_TRUE(Make("paper-2x8", {{"M", "7"}, {"N", "7"}}).ok());
  EXPECT_TRUE(Make("paper-2x8", {{"M", "5"}, {"N", "40"}}).ok());
}

TEST(ParamsTest, BadValuesNameTheField) {
  ExpectError(Make("paper-2x8", {{"N", "1"}}), "N");
  ExpectError(Make("paper-2x8", {{"M", "0"}}), "M");
  ExpectError(Make("paper-2x8", {{"B_total_Hz", "-5"}}), "B_total_Hz");
  ExpectError(Make("paper-2x8", {{"z_min_m", "50"}, {"z_max_m", "20"}}),
              "z_min_m");
  ExpectError(Make("paper-2x8", {{"bogus", "1"}}), "bogus");
  ExpectError(Make("paper-9x9", {}), "scenario");
  ExpectError(Make("paper-2x8", {{"T_max", "abc"}}), "T_max");
  ExpectError(Make("paper-2x8", {{"M", "2.5"}}), "M");
  ExpectError(Make("paper-2x8", {{"random_order", "maybe"}}), "random_order");
  ExpectError(Make("paper-2x8", {{"c1", "0.7"}}), "c1");
  ExpectError(Make("paper-2x8", {{"n0", "0"}}), "n0");
  ExpectError(Make("paper-2x8", {{"dt_s", "2"}}), "dt_s");
  ExpectError(Make("paper-2x8", {{"v_gu_min", "11"}}), "v_gu_min");
  ExpectError(Make("paper-2x8", {{"p_min_frac", "1.5"}}), "p_min_frac");
  ExpectError(Make("paper-2x8", {{"f_c", "nan"}}), "f_c");
}

TEST(ParamsTest, UnknownKeyListsKnownKeys) {
  EnvParams p;
  Status s = ApplyOverride("Btotal", "1", &p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("B_total_Hz"), std::string::npos);
}

TEST(ParamsTest, DescribeRoundTrips) {
  EnvParams p;
  p.B_total_Hz = 12345.678;
  p.M = 3;
  p.N = 4;
  p.reward = "system";
  p.obs_margin = true;
  p.obs_log_distance = true;
  std::string text = DescribeParams(p);
  EnvParams q;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    std::string line = text.substr(pos, nl - pos);
    size_t eq = line.find('=');
    ASSERT_TRUE(
        ApplyOverride(line.substr(0, eq), line.substr(eq + 1), &q).ok());
    pos = nl + 1;
  }
  EXPECT_EQ(DescribeParams(q), text);
  EXPECT_EQ(q.reward, "system");
  EXPECT_TRUE(q.obs_margin);
  EXPECT_TRUE(q.obs_log_distance);
  EXPECT_EQ(ParamKeys().size(), 27u);
}

TEST(ParamsTest, RewardIsPaperOrSystem) {
  EnvParams p;
  EXPECT_EQ(p.reward, "paper");
  ASSERT_TRUE(ApplyOverride("reward", "system", &p).ok());
  EXPECT_TRUE(p.system_reward());
  EXPECT_TRUE(p.Validate().ok());
  ASSERT_TRUE(ApplyOverride("reward", "team", &p).ok());
  EXPECT_EQ(p.Validate().message(),
            "reward: must be paper or system (got 'team')");
}

}  // namespace
}  // namespace gamatr::env
