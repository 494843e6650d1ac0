#include "bus/transport.h"

#include <algorithm>
#include <chrono>

#include "common/clock.h"
#include "gamatr.pb.h"

namespace gamatr::bus {

std::unique_ptr<google::protobuf::Message> NewMessageFor(
    const std::string& topic) {
  const TopicInfo* info = FindTopic(topic);
  if (!info) return nullptr;
  return std::unique_ptr<google::protobuf::Message>(info->prototype->New());
}

namespace {

// Parses and checks one payload; counts and logs a rejection.
std::unique_ptr<google::protobuf::Message> ParseChecked(
    const std::string& topic, const std::string& full_topic,
    const std::string& schema, uint32_t version, uint64_t hash,
    const void* data, size_t size, RejectCounts* rc,
    std::unique_ptr<google::protobuf::Message> reuse = nullptr) {
  // A reused message is cleared by the parse, which keeps its storage.
  std::unique_ptr<google::protobuf::Message> m =
      reuse ? std::move(reuse) : NewMessageFor(topic);
  std::string why;
  const Reject r =
      DecodePayload(schema, version, hash, data, size, m.get(), &why);
  if (r == Reject::kNone) return m;
  CountReject(r, rc);
  LogRejected(full_topic, why);
  return nullptr;
}

}  // namespace

Status DdsTransport::Open(const BusOptions& o,
                          std::unique_ptr<DdsTransport>* out) {
  std::unique_ptr<DdsTransport> t(new DdsTransport());
  GAMATR_RETURN_IF_ERROR(Participant::Open(o, &t->participant_));
  dds_entity_t ws = dds_create_waitset(t->participant_.handle());
  if (ws < 0) return Status::Unavailable("transport: waitset: " + DdsError(ws));
  t->waitset_ = Entity(ws);
  *out = std::move(t);
  return Status::Ok();
}

Status DdsTransport::IgnoreOwn(const std::string& topic) {
  if (readers_.count(topic))
    return Status::FailedPrecondition("ignore own: '" + topic +
                                      "' is subscribed already");
  ignore_own_.insert(topic);
  return Status::Ok();
}

Status DdsTransport::Subscribe(const std::string& topic) {
  if (readers_.count(topic)) return Status::Ok();
  auto r = std::make_unique<RawReader>();
  ReaderOptions ro;
  ro.ignore_own = ignore_own_.count(topic) > 0;
  GAMATR_RETURN_IF_ERROR(r->Open(participant_, topic, ro));
  dds_return_t rc = dds_waitset_attach(waitset_.get(), r->condition(), 0);
  if (rc != DDS_RETCODE_OK)
    return Status::Internal("transport: attach: " + DdsError(rc));
  readers_[topic] = std::move(r);
  rejected_[topic];
  return Status::Ok();
}

Status DdsTransport::Advertise(const std::string& topic) {
  if (writers_.count(topic)) return Status::Ok();
  auto w = std::make_unique<RawWriter>();
  GAMATR_RETURN_IF_ERROR(w->Open(participant_, topic));
  writers_.emplace(topic, std::move(w));
  return Status::Ok();
}

Status DdsTransport::Publish(const std::string& topic, const std::string& key,
                             const google::protobuf::Message& m,
                             double timeout_s) {
  GAMATR_RETURN_IF_ERROR(Advertise(topic));
  auto it = writers_.find(topic);
  buffer_.resize(m.ByteSizeLong());
  if (!m.SerializeToArray(buffer_.data(), static_cast<int>(buffer_.size()))) {
    return Status::Internal(topic + ": cannot serialise");
  }
  return it->second->Write(key, m.GetDescriptor()->full_name(), kSchemaVersion,
                           buffer_, timeout_s);
}

Status DdsTransport::Receive(std::vector<Incoming>* out, double timeout_s) {
  const size_t before = out->size();
  auto take_all = [&]() -> Status {
    for (auto& entry : readers_) {
      // Named, not bound: a structured binding cannot be captured (C++17).
      const std::string& topic = entry.first;
      RawReader* reader = entry.second.get();
      RejectCounts& rc = rejected_[topic];
      auto& spare = spare_[topic];
      const std::string& full = reader->topic();
      GAMATR_RETURN_IF_ERROR(reader->TakeEach(
          [&](const RawView& v) {
            Incoming in;
            in.topic = topic;
            in.key = v.key;
            in.valid = v.valid;
            in.state = v.state;
            if (v.valid) {
              std::unique_ptr<google::protobuf::Message> reuse;
              if (!spare.empty()) {
                reuse = std::move(spare.back());
                spare.pop_back();
              }
              in.msg = ParseChecked(topic, full, v.schema, v.version, v.hash,
                                    v.payload, v.payload_size, &rc,
                                    std::move(reuse));
              if (!in.msg) return;
            }
            out->push_back(std::move(in));
          },
          0));
    }
    return Status::Ok();
  };
  GAMATR_RETURN_IF_ERROR(take_all());
  if (out->size() > before || timeout_s == 0 || readers_.empty())
    return Status::Ok();
  dds_duration_t d = timeout_s < 0
                         ? DDS_INFINITY
                         : static_cast<dds_duration_t>(timeout_s * 1e9);
  dds_return_t w = dds_waitset_wait(waitset_.get(), nullptr, 0, d);
  if (w < 0) return Status::Unavailable("transport: wait: " + DdsError(w));
  return take_all();
}

void DdsTransport::Recycle(std::vector<Incoming>* in) {
  for (Incoming& i : *in) {
    if (!i.msg) continue;
    auto it = spare_.find(i.topic);
    if (it == spare_.end() || it->second.size() >= kSparePerTopic) continue;
    it->second.push_back(std::move(i.msg));
  }
  in->clear();
}

int DdsTransport::Matched(const std::string& topic) const {
  auto it = writers_.find(topic);
  return it == writers_.end() ? 0 : it->second->Matched();
}

int DdsTransport::MatchedOf(const std::string& topic,
                            const std::vector<std::string>& names) const {
  auto it = writers_.find(topic);
  if (it == writers_.end()) return 0;
  const std::vector<std::string> matched = it->second->MatchedNames();
  int n = 0;
  for (const auto& name : names) {
    if (std::find(matched.begin(), matched.end(), name) != matched.end()) ++n;
  }
  return n;
}

Status DdsTransport::Drain(const std::string& topic, double timeout_s) {
  auto it = writers_.find(topic);
  if (it == writers_.end())
    return Status::InvalidArgument("drain: topic '" + topic +
                                   "' not advertised");
  const RawWriter& w = *it->second;
  const double deadline = MonotonicSeconds() + timeout_s;
  // A reader that dies is matched until its lease expires; once it is
  // unmatched, "every matched reader acknowledged" holds trivially. So the
  // wait is over only when a reader is still matched after its acks.
  for (;;) {
    const double left = deadline - MonotonicSeconds();
    if (left <= 0 || !w.WaitMatched(1, left)) {
      return Status::Timeout(topic + ": no reader acknowledged in " +
                             std::to_string(timeout_s) + " s");
    }
    Status s = w.WaitForAcks(std::max(0.0, deadline - MonotonicSeconds()));
    if (!s.ok()) return s;
    if (w.Matched() >= 1) return Status::Ok();
  }
}

Status DdsTransport::WaitForReaders(const std::string& topic,
                                    const std::string& name_prefix, int n,
                                    double timeout_s) {
  GAMATR_RETURN_IF_ERROR(Advertise(topic));
  const RawWriter& w = *writers_.at(topic);
  if (w.WaitMatchedNamed(name_prefix, n, timeout_s)) return Status::Ok();
  const int k = w.MatchedNamed(name_prefix);
  return Status::Timeout(topic + ": " + std::to_string(k) + " of " +
                         std::to_string(n) + " '" + name_prefix +
                         "' readers matched");
}

bool DdsTransport::WaitMatched(const std::string& topic, int n,
                               double timeout_s) const {
  auto it = writers_.find(topic);
  return it != writers_.end() && it->second->WaitMatched(n, timeout_s);
}

// ---- in-process -----------------------------------------------------------

namespace {
bool Latched(const std::string& topic) {
  const TopicInfo* info = FindTopic(topic);
  return info &&
         (info->qos == QosClass::kLatched || info->qos == QosClass::kMetrics ||
          info->qos == QosClass::kHeartbeat);
}
}  // namespace

void LocalHub::Publish(const Item& item) {
  std::lock_guard<std::mutex> lock(mu_);
  if (Latched(item.topic)) latched_[item.topic][item.key] = item.bytes;
  for (size_t i = 0; i < subs_.size(); ++i) {
    if (item.from == static_cast<int>(i) && ignore_own_[i].count(item.topic))
      continue;
    for (const auto& t : subs_[i]) {
      if (t == item.topic) queues_[i].push_back(item);
    }
  }
  cv_.notify_all();
}

void LocalHub::IgnoreOwn(int id, const std::string& topic) {
  std::lock_guard<std::mutex> lock(mu_);
  ignore_own_[id].insert(topic);
}

int LocalHub::Attach() {
  std::lock_guard<std::mutex> lock(mu_);
  queues_.emplace_back();
  subs_.emplace_back();
  ignore_own_.emplace_back();
  return static_cast<int>(queues_.size()) - 1;
}

void LocalHub::Subscribe(int id, const std::string& topic) {
  std::lock_guard<std::mutex> lock(mu_);
  subs_[id].push_back(topic);
  for (const auto& [key, bytes] : latched_[topic])
    queues_[id].push_back({topic, key, bytes, true});
  cv_.notify_all();
}

std::vector<LocalHub::Item> LocalHub::Drain(int id, double timeout_s) {
  std::unique_lock<std::mutex> lock(mu_);
  if (queues_[id].empty() && timeout_s != 0) {
    auto pred = [&] { return !queues_[id].empty(); };
    if (timeout_s < 0) {
      cv_.wait(lock, pred);
    } else {
      cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), pred);
    }
  }
  std::vector<Item> out(queues_[id].begin(), queues_[id].end());
  queues_[id].clear();
  return out;
}

void LocalHub::Gone(const std::string& topic, const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  latched_[topic].erase(key);
  for (size_t i = 0; i < subs_.size(); ++i) {
    for (const auto& t : subs_[i]) {
      if (t == topic) queues_[i].push_back({topic, key, "", false});
    }
  }
  cv_.notify_all();
}

void LocalHub::Unlatch(const std::string& topic, const std::string& key) {
  std::lock_guard<std::mutex> lock(mu_);
  latched_[topic].erase(key);
}

Status LocalTransport::Subscribe(const std::string& topic) {
  if (!FindTopic(topic))
    return Status::InvalidArgument("topic: unknown '" + topic + "'");
  hub_->Subscribe(id_, topic);
  subscribed_.insert(topic);
  rejected_[topic];
  return Status::Ok();
}

Status LocalTransport::IgnoreOwn(const std::string& topic) {
  if (!FindTopic(topic))
    return Status::InvalidArgument("topic: unknown '" + topic + "'");
  if (subscribed_.count(topic))
    return Status::FailedPrecondition("ignore own: '" + topic +
                                      "' is subscribed already");
  hub_->IgnoreOwn(id_, topic);
  return Status::Ok();
}

Status LocalTransport::Publish(const std::string& topic, const std::string& key,
                               const google::protobuf::Message& m, double) {
  if (!FindTopic(topic))
    return Status::InvalidArgument("topic: unknown '" + topic + "'");
  hub_->Publish({topic, key, m.SerializeAsString(), true, id_});
  return Status::Ok();
}

Status LocalTransport::Receive(std::vector<Incoming>* out, double timeout_s) {
  for (auto& item : hub_->Drain(id_, timeout_s)) {
    Incoming in;
    in.topic = item.topic;
    in.key = item.key;
    in.valid = item.valid;
    in.state = item.valid ? InstanceState::kAlive : InstanceState::kNoWriters;
    if (item.valid) {
      const TopicInfo* info = FindTopic(item.topic);
      // In-process bytes cannot be corrupted: their hash is taken here.
      in.msg = ParseChecked(
          item.topic, item.topic, info->schema(), kSchemaVersion,
          PayloadHash(item.bytes.data(), item.bytes.size()), item.bytes.data(),
          item.bytes.size(), &rejected_[item.topic]);
      if (!in.msg) continue;
    }
    out->push_back(std::move(in));
  }
  return Status::Ok();
}

}  // namespace gamatr::bus
