#include "bus/metrics.h"

#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <string>

namespace gamatr::bus::metrics {
namespace {

// The table follows Prometheus's naming rules: one family per name, counters
// end in _total, histograms in _seconds (all of ours are times) with
// ascending bounds, label keys are valid and never the reserved `le`.
TEST(MetricsTest, DefinitionsFollowThePrometheusNamingRules) {
  const std::regex metric_name("^gamatr_[a-z_]+$");
  const std::regex label_name("^[a-zA-Z_][a-zA-Z0-9_]*$");
  std::set<std::string> names, exposed;
  for (const Definition& d : Definitions()) {
    EXPECT_TRUE(names.insert(d.name).second) << "twice: " << d.name;
    EXPECT_EQ(Find(d.name), &d);
    ASSERT_NE(d.help, nullptr);
    EXPECT_GT(std::string(d.help).size(), 10u) << d.name;
    if (!d.exposed) continue;
    const std::string e = d.exposed;
    EXPECT_TRUE(exposed.insert(e).second) << "exposed twice: " << e;
    EXPECT_TRUE(std::regex_match(e, metric_name)) << e;
    const auto ends = [&](const std::string& suffix) {
      return e.size() > suffix.size() &&
             e.compare(e.size() - suffix.size(), suffix.size(), suffix) == 0;
    };
    switch (d.kind) {
      case Kind::kCounter:
        EXPECT_TRUE(ends("_total")) << e;
        EXPECT_TRUE(d.bounds.empty()) << e;
        break;
      case Kind::kHistogram:
        EXPECT_TRUE(ends("_seconds")) << e;
        ASSERT_FALSE(d.bounds.empty()) << e;
        for (size_t i = 1; i < d.bounds.size(); ++i)
          EXPECT_LT(d.bounds[i - 1], d.bounds[i]) << e;
        break;
      case Kind::kGauge:
        EXPECT_FALSE(ends("_total")) << e;
        EXPECT_TRUE(d.bounds.empty()) << e;
        break;
    }
    std::set<std::string> keys;
    for (const char* k : d.labels) keys.insert(k);
    if (d.source_label) {
      EXPECT_TRUE(keys.insert(d.source_label).second)
          << e << ": source label clashes";
    }
    for (const std::string& k : keys) {
      EXPECT_TRUE(std::regex_match(k, label_name)) << e << " label " << k;
      EXPECT_NE(k, "le") << e;
    }
  }
  EXPECT_EQ(Find("no_such_metric"), nullptr);
  EXPECT_FALSE(exposed.count(kExposedConnectedSims));
}

TEST(MetricsTest, HistogramCountsPerBucketAndMeansPerWindow) {
  Histogram h(kStepSeconds);
  const Definition* d = Find(kStepSeconds);
  // A value equal to a bound belongs to that bound's bucket (le).
  h.Observe(d->bounds[0]);
  h.Observe(d->bounds[0] * 1.5);
  h.Observe(1e9);  // +Inf
  msg::Metric m;
  h.Fill(&m);
  ASSERT_EQ(m.histogram().counts_size(),
            static_cast<int>(d->bounds.size()) + 1);
  EXPECT_EQ(m.histogram().counts(0), 1u);
  EXPECT_EQ(m.histogram().counts(1), 1u);
  EXPECT_EQ(m.histogram().counts(m.histogram().counts_size() - 1), 1u);
  EXPECT_DOUBLE_EQ(m.histogram().sum(), d->bounds[0] * 2.5 + 1e9);
  EXPECT_DOUBLE_EQ(m.value(), (d->bounds[0] * 2.5 + 1e9) / 3);
  h.Fill(&m);  // no observation since: the last mean, the same counts
  EXPECT_DOUBLE_EQ(m.value(), (d->bounds[0] * 2.5 + 1e9) / 3);
  EXPECT_EQ(h.count(), 3u);
}

}  // namespace
}  // namespace gamatr::bus::metrics
