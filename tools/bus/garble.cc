#include "garble.h"

#include <memory>

#include "bus/topics.h"
#include "gamatr.pb.h"

namespace gamatr::tool {

namespace {

// A well-formed message of `topic` whose fields disagree (CheckMessage
// rejects it); empty if the topic has no consistency check.
std::string InconsistentPayload(const std::string& topic) {
  if (topic == bus::kPairingTopic) {
    msg::PairingBroadcast b;
    b.set_run("garble");
    auto* e = b.add_envs();
    e->add_gus(3);
    e->add_gus(1);  // not ascending
    return b.SerializeAsString();
  }
  if (topic == bus::kTrajectoryTopic) {
    msg::TrajectorySegment s;
    s.set_run("garble");
    s.set_num_steps(1000000000);  // a declared shape far beyond its arrays
    s.set_num_envs(1);
    s.set_num_gus(8);
    s.set_obs_dim(16);
    return s.SerializeAsString();
  }
  if (topic == bus::kWeightsTopic) {
    msg::PolicyWeights w;
    w.set_run("garble");
    auto* t = w.add_tensors();
    t->set_name("body.0.weight");
    t->add_shape(2);
    t->add_shape(3);
    for (int i = 0; i < 5; ++i) t->add_data(1);  // 5 values for 2 x 3
    w.set_checksum(bus::WeightsChecksum(w));
    return w.SerializeAsString();
  }
  if (topic == bus::kControlTopic) {
    msg::Control c;
    c.set_run("garble");
    c.set_kind(static_cast<msg::Control::Kind>(77));
    return c.SerializeAsString();
  }
  if (topic == bus::kMetricsTopic) {
    msg::Metric m;
    m.set_source("garble");  // and no name
    m.set_value(1);
    return m.SerializeAsString();
  }
  if (topic == bus::kHelloTopic) {
    msg::Hello h;
    h.set_role("sim");  // and no instance
    return h.SerializeAsString();
  }
  if (topic == bus::kTraceTopic) {
    msg::EpisodeTrace t;
    t.set_run("garble");
    t.set_num_gus(2);
    for (int i = 0; i < 4; ++i) t.add_uav_xyz(0);  // not 3 per step
    return t.SerializeAsString();
  }
  return "";
}

}  // namespace

Status Garbler::Create(const std::string& topic, uint64_t seed,
                       std::unique_ptr<Garbler>* out) {
  const bus::TopicInfo* info = bus::FindTopic(topic);
  if (!info) return Status::InvalidArgument("topic: unknown '" + topic + "'");
  if (InconsistentPayload(topic).empty()) {
    return Status::InvalidArgument("topic: '" + topic +
                                   "' is not received by a gamatr service");
  }
  out->reset(new Garbler(info, seed));
  return Status::Ok();
}

Garbler::Garbler(const bus::TopicInfo* info, uint64_t seed)
    : info_(info),
      rng_(seed ^ std::hash<std::string>{}(info->name)),
      valid_(InconsistentPayload(info->name)),
      inconsistent_(valid_) {}

GarbledSample Garbler::Make(uint64_t i) {
  GarbledSample g;
  g.schema = info_->schema();
  g.version = bus::kSchemaVersion;
  g.payload = valid_;
  g.hash = bus::PayloadHash(g.payload.data(), g.payload.size());
  switch (i % 6) {
    case 0: {
      g.kind = "truncated";
      std::uniform_int_distribution<size_t> len(0, g.payload.size() - 1);
      g.payload.resize(len(rng_));
      break;
    }
    case 1: {
      g.kind = "bit-flipped";
      std::uniform_int_distribution<size_t> pos(0, g.payload.size() * 8 - 1);
      std::uniform_int_distribution<int> n(1, 8);
      const std::string before = g.payload;
      for (int k = n(rng_); k > 0 || g.payload == before; --k) {
        const size_t b = pos(rng_);
        g.payload[b / 8] = static_cast<char>(g.payload[b / 8] ^ (1 << (b % 8)));
      }
      break;
    }
    case 2: {
      g.kind = "schema";
      const auto& all = bus::AllTopics();
      std::uniform_int_distribution<size_t> pick(0, all.size());
      const size_t k = pick(rng_);
      g.schema = k < all.size() && all[k].schema() != info_->schema()
                     ? all[k].schema()
                     : "gamatr.msg.NoSuchMessage";
      break;
    }
    case 3: {
      g.kind = "version";
      std::uniform_int_distribution<uint32_t> v(1, 1u << 31);
      g.version = bus::kSchemaVersion + v(rng_);
      break;
    }
    case 4:
      g.kind = "inconsistent";
      g.payload = inconsistent_;
      g.hash = bus::PayloadHash(g.payload.data(), g.payload.size());
      break;
    default: {
      g.kind = "huge-size";
      // Field 1, length-delimited, declaring 2^31 - 16 bytes; 3 follow.
      g.payload = std::string("\x0a\xf0\xff\xff\xff\x07", 6) + "abc";
      g.hash = bus::PayloadHash(g.payload.data(), g.payload.size());
      break;
    }
  }
  std::unique_ptr<google::protobuf::Message> m(info_->prototype->New());
  std::string why;
  g.expect = bus::DecodePayload(g.schema, g.version, g.hash, g.payload.data(),
                                g.payload.size(), m.get(), &why);
  return g;
}

}  // namespace gamatr::tool
