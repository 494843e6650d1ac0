#include "common/fields.h"

#include <gtest/gtest.h>

namespace gamatr {
namespace {

struct Opts {
  int n = 1;
  double x = 0.5;
  bool on = false;
  std::string name = "a";
};

const std::vector<FieldRef<Opts>>& Table() {
  static const std::vector<FieldRef<Opts>> t = {
      FieldRef<Opts>::Int("n", &Opts::n),
      FieldRef<Opts>::Double("x", &Opts::x),
      FieldRef<Opts>::Bool("on", &Opts::on),
      FieldRef<Opts>::String("name", &Opts::name),
  };
  return t;
}

TEST(FieldsTest, AppliesEveryKind) {
  Opts o;
  ASSERT_TRUE(ApplyField(Table(), "", "n", "-42", &o).ok());
  ASSERT_TRUE(ApplyField(Table(), "", "x", "2.5e-3", &o).ok());
  ASSERT_TRUE(ApplyField(Table(), "", "on", "true", &o).ok());
  ASSERT_TRUE(ApplyField(Table(), "", "name", "b c", &o).ok());
  EXPECT_EQ(o.n, -42);
  EXPECT_DOUBLE_EQ(o.x, 2.5e-3);
  EXPECT_TRUE(o.on);
  EXPECT_EQ(o.name, "b c");
  EXPECT_EQ(DescribeFields(Table(), o),
            "n=-42\nx=0.0025000000000000001\n"
            "on=true\nname=b c\n");
  EXPECT_EQ(FieldKeys(Table()),
            (std::vector<std::string>{"n", "x", "on", "name"}));
}

TEST(FieldsTest, BadValuesNameTheKeyAndLeaveTheMember) {
  Opts o;
  for (const char* v : {"", "1.5", "12x", "99999999999"}) {
    Status s = ApplyField(Table(), "", "n", v, &o);
    ASSERT_FALSE(s.ok()) << v;
    EXPECT_EQ(s.message().rfind("n: expected an integer", 0), 0u)
        << s.message();
  }
  for (const char* v : {"", "nan", "inf", "1e999", "0.5.5"}) {
    Status s = ApplyField(Table(), "", "x", v, &o);
    ASSERT_FALSE(s.ok()) << v;
    EXPECT_EQ(s.message().rfind("x: expected a finite number", 0), 0u)
        << s.message();
  }
  EXPECT_FALSE(ApplyField(Table(), "", "on", "yes", &o).ok());
  EXPECT_EQ(o.n, 1);
  EXPECT_DOUBLE_EQ(o.x, 0.5);
  EXPECT_FALSE(o.on);
  Status s = ApplyField(Table(), "sec.", "nope", "1", &o);
  EXPECT_EQ(s.message(), "sec.nope: unknown key (known: n, x, on, name)");
}

}  // namespace
}  // namespace gamatr
