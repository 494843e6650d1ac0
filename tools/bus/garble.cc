#include "garble.h"

#include <memory>

#include "bus/topics.h"
#include "gamatr.pb.h"

namespace gamatr::tool {

namespace {

// A well-formed message of each schema whose fields disagree (CheckMessage
// rejects it). Chosen by the topic table's schema, not the topic's name.
void MakeInconsistent(msg::PairingBroadcast* b) {
  auto* e = b->add_envs();
  e->add_gus(3);
  e->add_gus(1);  // not ascending
}
void MakeInconsistent(msg::TrajectorySegment* s) {
  s->set_num_steps(1000000000);  // a declared shape far beyond its arrays
  s->set_num_envs(1);
  s->set_num_gus(8);
  s->set_obs_dim(16);
}
void MakeInconsistent(msg::PolicyWeights* w) {
  auto* t = w->add_tensors();
  t->set_name("body.0.weight");
  t->add_shape(2);
  t->add_shape(3);
  for (int i = 0; i < 5; ++i) t->add_data(1);  // 5 values for 2 x 3
  w->set_checksum(bus::WeightsChecksum(*w));
}
void MakeInconsistent(msg::Control* c) {
  c->set_kind(static_cast<msg::Control::Kind>(77));
}
void MakeInconsistent(msg::Metric* m) {
  m->set_source("garble");  // and no name
  m->set_value(1);
}
void MakeInconsistent(msg::Hello* h) {
  h->set_role("sim");  // and no instance
}
void MakeInconsistent(msg::EpisodeTrace* t) {
  t->set_num_gus(2);
  for (int i = 0; i < 4; ++i) t->add_uav_xyz(0);  // not 3 per step
}

// The message's run, if its schema has one, is "garble".
void SetRun(google::protobuf::Message* m) {
  const auto* f = m->GetDescriptor()->FindFieldByName("run");
  if (f && f->type() == google::protobuf::FieldDescriptor::TYPE_STRING &&
      !f->is_repeated())
    m->GetReflection()->SetString(m, f, "garble");
}

// *out: an inconsistent message of T, if the topic's schema is T.
template <class T>
bool TryInconsistent(const google::protobuf::Message& prototype,
                     std::string* out) {
  if (prototype.GetDescriptor() != T::descriptor()) return false;
  T m;
  SetRun(&m);
  MakeInconsistent(&m);
  *out = m.SerializeAsString();
  return true;
}

// The serialised inconsistent message of the topic's schema; empty if the
// schema has no consistency check (the probe topics).
std::string InconsistentPayload(const bus::TopicInfo& info) {
  std::string out;
  const google::protobuf::Message& p = *info.prototype;
  (TryInconsistent<msg::PairingBroadcast>(p, &out) ||
   TryInconsistent<msg::TrajectorySegment>(p, &out) ||
   TryInconsistent<msg::PolicyWeights>(p, &out) ||
   TryInconsistent<msg::Control>(p, &out) ||
   TryInconsistent<msg::Metric>(p, &out) ||
   TryInconsistent<msg::Hello>(p, &out) ||
   TryInconsistent<msg::EpisodeTrace>(p, &out));
  return out;
}

}  // namespace

Status Garbler::Create(const std::string& topic, uint64_t seed,
                       std::unique_ptr<Garbler>* out) {
  const bus::TopicInfo* info = bus::FindTopic(topic);
  if (!info) return Status::InvalidArgument("topic: unknown '" + topic + "'");
  if (InconsistentPayload(*info).empty()) {
    return Status::InvalidArgument("topic: '" + topic +
                                   "' is not received by a gamatr service");
  }
  out->reset(new Garbler(info, seed));
  return Status::Ok();
}

Garbler::Garbler(const bus::TopicInfo* info, uint64_t seed)
    : info_(info),
      rng_(seed ^ std::hash<std::string>{}(info->name)),
      valid_(InconsistentPayload(*info)),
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
