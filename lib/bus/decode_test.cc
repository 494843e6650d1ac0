// bus::DecodePayload, the decoder of every received envelope, and the
// consistency checks behind it; the regression inputs of envelope_fuzz and
// weights_fuzz findings.
#include <gtest/gtest.h>

#include <string>

#include "bus/bus.h"
#include "gamatr.pb.h"

namespace gamatr::bus {
namespace {

std::string Bytes(const google::protobuf::Message& m) {
  return m.SerializeAsString();
}

Reject Decode(const std::string& schema, uint32_t version,
              const std::string& payload, google::protobuf::Message* m,
              std::string* why) {
  return DecodePayload(schema, version, payload.data(), payload.size(), m, why);
}

TEST(DecodeTest, EachReasonIsReportedAndCounted) {
  msg::Metric good;
  good.set_name("iterations");
  good.set_value(3);
  msg::Metric m;
  std::string why;
  EXPECT_EQ(Decode("gamatr.msg.Metric", kSchemaVersion, Bytes(good), &m, &why),
            Reject::kNone);
  EXPECT_EQ(m.value(), 3);
  EXPECT_EQ(Decode("gamatr.msg.Hello", kSchemaVersion, Bytes(good), &m, &why),
            Reject::kSchema);
  EXPECT_EQ(why, "unknown schema 'gamatr.msg.Hello'");
  EXPECT_EQ(
      Decode("gamatr.msg.Metric", kSchemaVersion + 1, Bytes(good), &m, &why),
      Reject::kVersion);
  EXPECT_EQ(
      Decode("gamatr.msg.Metric", kSchemaVersion, "\xff\xff\xff", &m, &why),
      Reject::kBytes);
  msg::Metric unnamed;
  EXPECT_EQ(
      Decode("gamatr.msg.Metric", kSchemaVersion, Bytes(unnamed), &m, &why),
      Reject::kInconsistent);
  EXPECT_EQ(why, "metric: empty name");
  RejectCounts c;
  for (Reject r : {Reject::kNone, Reject::kSchema, Reject::kVersion,
                   Reject::kBytes, Reject::kBytes, Reject::kInconsistent})
    CountReject(r, &c);
  EXPECT_EQ(c.bad_schema, 1u);
  EXPECT_EQ(c.bad_version, 1u);
  EXPECT_EQ(c.bad_bytes, 2u);
  EXPECT_EQ(c.inconsistent, 1u);
  EXPECT_EQ(c.total(), 5u);
}

// weights_fuzz found that a shape whose product overflows int64 (here
// 2^26 x 2^26 x 18) was multiplied before it was bounded.
TEST(DecodeTest, WeightsShapeWhoseProductOverflowsIsRejected) {
  msg::PolicyWeights w;
  auto* t = w.add_tensors();
  t->set_name("body.0.weight");
  t->add_shape(int64_t{1} << 26);
  t->add_shape(int64_t{1} << 26);
  t->add_shape(18);
  w.set_checksum(WeightsChecksum(w));
  EXPECT_EQ(CheckMessage(w).message(), "weights.body.0.weight: bad shape");
  // The bound is on the product: 2^13 x 2^13 passes, x 2 more does not.
  t->clear_shape();
  t->add_shape(int64_t{1} << 13);
  t->add_shape(int64_t{1} << 13);
  t->add_shape(2);
  EXPECT_EQ(CheckMessage(w).message(), "weights.body.0.weight: bad shape");
  t->clear_shape();
  t->add_shape(2);
  t->add_shape(3);
  for (int i = 0; i < 6; ++i) t->add_data(1);
  w.set_checksum(WeightsChecksum(w));
  EXPECT_TRUE(CheckMessage(w).ok());
  t->add_shape(-1);
  EXPECT_EQ(CheckMessage(w).message(), "weights.body.0.weight: bad shape");
}

}  // namespace
}  // namespace gamatr::bus
