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
  return DecodePayload(schema, version,
                       PayloadHash(payload.data(), payload.size()),
                       payload.data(), payload.size(), m, why);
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
  // The payload changed after the writer hashed it (one bit, or cut short).
  std::string flipped = Bytes(good), cut = Bytes(good);
  const uint64_t hash = PayloadHash(flipped.data(), flipped.size());
  flipped[1] ^= 0x10;
  cut.pop_back();
  for (const std::string* p : {&flipped, &cut}) {
    EXPECT_EQ(DecodePayload("gamatr.msg.Metric", kSchemaVersion, hash,
                            p->data(), p->size(), &m, &why),
              Reject::kChecksum);
    EXPECT_EQ(why.rfind("payload hash mismatch", 0), 0u) << why;
  }
  msg::Metric unnamed;
  EXPECT_EQ(
      Decode("gamatr.msg.Metric", kSchemaVersion, Bytes(unnamed), &m, &why),
      Reject::kInconsistent);
  EXPECT_EQ(why, "metric: empty name");
  RejectCounts c;
  for (Reject r :
       {Reject::kNone, Reject::kSchema, Reject::kVersion, Reject::kChecksum,
        Reject::kBytes, Reject::kBytes, Reject::kInconsistent})
    CountReject(r, &c);
  EXPECT_EQ(c.bad_schema, 1u);
  EXPECT_EQ(c.bad_version, 1u);
  EXPECT_EQ(c.bad_checksum, 1u);
  EXPECT_EQ(c.bad_bytes, 2u);
  EXPECT_EQ(c.inconsistent, 1u);
  EXPECT_EQ(c.total(), 6u);
  for (const RejectReason& r : RejectReasons())
    EXPECT_EQ(c.of(r.reason), r.reason == Reject::kBytes ? 2u : 1u) << r.label;
}

// Every topic received from outside has a consistency check.
TEST(DecodeTest, ControlHelloAndTraceAreChecked) {
  msg::Control c;
  c.set_kind(static_cast<msg::Control::Kind>(77));
  EXPECT_EQ(CheckMessage(c).message(), "control: unknown kind 77");
  c.set_kind(msg::Control::START_ITERATION);
  EXPECT_TRUE(CheckMessage(c).ok());
  msg::Hello h;
  EXPECT_EQ(CheckMessage(h).message(), "hello: empty instance");
  h.set_instance("sim-1");
  EXPECT_TRUE(CheckMessage(h).ok());
  msg::EpisodeTrace t;
  t.set_num_gus(2);
  for (int i = 0; i < 6; ++i) t.add_uav_xyz(0);  // 2 steps
  for (int i = 0; i < 8; ++i) t.add_gu_xy(0);    // 2 x 2 x 2
  t.add_pairing_start(1);
  EXPECT_TRUE(CheckMessage(t).ok());
  t.add_gu_xy(0);
  EXPECT_EQ(CheckMessage(t).message(), "trace.gu_xy: not steps x num_gus x 2");
  t.mutable_gu_xy()->RemoveLast();
  t.add_uav_xyz(0);
  EXPECT_EQ(CheckMessage(t).message(), "trace.uav_xyz: not 3 per step");
  t.mutable_uav_xyz()->RemoveLast();
  t.add_pairing_end(2);
  EXPECT_EQ(CheckMessage(t).message(), "trace.pairing: GU index >= num_gus");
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
