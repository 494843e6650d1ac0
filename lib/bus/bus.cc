#include "bus/bus.h"

#include <spdlog/spdlog.h>
#include <xxhash.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <map>
#include <mutex>

#include "bus/loopback_config.h"
#include "bus/security.h"
#include "common/clock.h"
#include "gamatr.pb.h"
#include "gamatr_topics.h"

namespace gamatr::bus {

namespace {

dds_duration_t ToDuration(double s) {
  if (s < 0) return DDS_INFINITY;
  return static_cast<dds_duration_t>(s * 1e9);
}

// Domains created by this process, shared by its participants: deleting a
// domain deletes its participants, so it lives as long as any of them.
std::mutex g_domains_mu;
std::map<uint32_t, std::weak_ptr<Entity>> g_domains;

}  // namespace

const char* LoopbackConfig() { return kLoopbackConfigXml; }

std::string DdsError(dds_return_t rc) {
  return std::string(dds_strretcode(rc)) + " (" + std::to_string(rc) + ")";
}

void Entity::Reset() {
  if (e_ > 0) dds_delete(e_);
  e_ = 0;
}

Status BusOptions::Validate() const {
  if (domain_id > kMaxDomainId) {
    return Status::InvalidArgument(
        "domain_id: must be <= " + std::to_string(kMaxDomainId) + " (got " +
        std::to_string(domain_id) + ")");
  }
  if (topic_prefix.empty())
    return Status::InvalidArgument("topic_prefix: must not be empty");
  for (char c : topic_prefix) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) {
      return Status::InvalidArgument(
          "topic_prefix: only letters, digits and '_' (got '" + topic_prefix +
          "')");
    }
  }
  if (!(qos.liveliness_lease_s > 0))
    return Status::InvalidArgument("liveliness_lease_s: must be > 0");
  if (endpoint_name.size() > 256)
    return Status::InvalidArgument("endpoint_name: at most 256 bytes (got " +
                                   std::to_string(endpoint_name.size()) + ")");
  if (!security_dir.empty())
    GAMATR_RETURN_IF_ERROR(CheckSecurityDir(security_dir));
  return Status::Ok();
}

Status Participant::Open(const BusOptions& o, Participant* out) {
  GAMATR_RETURN_IF_ERROR(o.Validate());
  Participant p;
  p.options_ = o;
  const std::string cfg =
      o.config == "loopback" ? std::string(LoopbackConfig()) : o.config;
  {
    std::lock_guard<std::mutex> lock(g_domains_mu);
    auto it = g_domains.find(o.domain_id);
    if (it != g_domains.end()) p.domain_ = it->second.lock();
    if (!p.domain_ && !cfg.empty()) {
      dds_entity_t d = dds_create_domain(o.domain_id, cfg.c_str());
      if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
        return Status::Unavailable("bus: cannot create DDS domain " +
                                   std::to_string(o.domain_id) +
                                   " with the given config: " + DdsError(d));
      }
      if (d > 0) {
        p.domain_ = std::make_shared<Entity>(d);
        g_domains[o.domain_id] = p.domain_;
      }
    }
  }
  dds_qos_t* pq = nullptr;
  if (!o.security_dir.empty()) {
    pq = dds_create_qos();
    const Status s = SetSecurityQos(o.security_dir, pq);
    if (!s.ok()) {
      dds_delete_qos(pq);
      return s;
    }
  }
  dds_entity_t pp = dds_create_participant(o.domain_id, pq, nullptr);
  if (pq) dds_delete_qos(pq);
  if (pp < 0) {
    return Status::Unavailable(
        "bus: cannot create participant on domain " +
        std::to_string(o.domain_id) + ": " + DdsError(pp) +
        (o.security_dir.empty()
             ? std::string()
             : " (secure " + o.security_dir +
                   ": the credentials were refused; Cyclone's log above says "
                   "why, e.g. an expired certificate)"));
  }
  p.participant_ = Entity(pp);
  *out = std::move(p);
  return Status::Ok();
}

std::string Participant::TopicName(const std::string& base) const {
  return options_.topic_prefix + "_" + base;
}

Status Participant::GetTopic(const std::string& base, dds_entity_t* topic) {
  for (auto& [name, t] : topics_) {
    if (name == base) {
      *topic = t->get();
      return Status::Ok();
    }
  }
  const TopicInfo* info = FindTopic(base);
  if (!info) return Status::InvalidArgument("topic: unknown '" + base + "'");
  dds_qos_t* q = MakeQos(info->qos, options_.qos);
  dds_entity_t t =
      dds_create_topic(participant_.get(), &gamatr_bus_Envelope_desc,
                       TopicName(base).c_str(), q, nullptr);
  dds_delete_qos(q);
  if (t < 0) return Status::Unavailable("topic " + base + ": " + DdsError(t));
  topics_.emplace_back(base, std::make_shared<Entity>(t));
  *topic = t;
  return Status::Ok();
}

Status RawWriter::Open(Participant& p, const std::string& base) {
  dds_entity_t topic;
  GAMATR_RETURN_IF_ERROR(p.GetTopic(base, &topic));
  const TopicInfo* info = FindTopic(base);
  dds_qos_t* q = MakeQos(info->qos, p.options().qos);
  dds_entity_t w = dds_create_writer(p.handle(), topic, q, nullptr);
  dds_delete_qos(q);
  if (w == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    return Status::FailedPrecondition(
        "writer " + base + ": not allowed by the permissions of this " +
        "identity (secure " + p.options().security_dir + "): " + DdsError(w));
  }
  if (w < 0) return Status::Unavailable("writer " + base + ": " + DdsError(w));
  writer_ = Entity(w);
  topic_ = p.TopicName(base);
  dds_return_t rc = dds_set_status_mask(w, DDS_PUBLICATION_MATCHED_STATUS);
  if (rc != DDS_RETCODE_OK)
    return Status::Unavailable("writer " + base +
                               ": status mask: " + DdsError(rc));
  const dds_entity_t ws = dds_create_waitset(p.handle());
  if (ws < 0)
    return Status::Unavailable("writer " + base + ": waitset: " + DdsError(ws));
  waitset_ = Entity(ws);
  rc = dds_waitset_attach(waitset_.get(), w, w);
  if (rc != DDS_RETCODE_OK)
    return Status::Unavailable("writer " + base +
                               ": waitset attach: " + DdsError(rc));
  return Status::Ok();
}

Status RawWriter::Write(const std::string& key, const std::string& schema,
                        uint32_t version, const std::string& payload,
                        double timeout_s) {
  return WriteWithHash(key, schema, version,
                       PayloadHash(payload.data(), payload.size()), payload,
                       timeout_s);
}

Status RawWriter::WriteWithHash(const std::string& key,
                                const std::string& schema, uint32_t version,
                                uint64_t hash, const std::string& payload,
                                double timeout_s) {
  gamatr_bus_Envelope s;
  s.key = const_cast<char*>(key.c_str());
  s.schema = const_cast<char*>(schema.c_str());
  s.version = version;
  s.payload_hash = hash;
  s.payload._maximum = static_cast<uint32_t>(payload.size());
  s.payload._length = static_cast<uint32_t>(payload.size());
  s.payload._buffer =
      reinterpret_cast<uint8_t*>(const_cast<char*>(payload.data()));
  s.payload._release = false;
  const double deadline = timeout_s < 0 ? -1 : MonotonicSeconds() + timeout_s;
  int attempts = 0;
  for (;;) {
    dds_return_t rc = dds_write(writer_.get(), &s);
    ++attempts;
    if (rc == DDS_RETCODE_OK) return Status::Ok();
    if (rc != DDS_RETCODE_TIMEOUT) {
      return Status::Unavailable(topic_ + ": write failed: " + DdsError(rc));
    }
    // Back-pressure: the reliable writer's history is full of unacknowledged
    // samples. Each attempt already blocked max_blocking_s; try again.
    if (deadline >= 0 && MonotonicSeconds() >= deadline) {
      return Status::Timeout(
          topic_ + ": write of " + std::to_string(payload.size()) +
          " bytes not accepted within " + std::to_string(timeout_s) + " s (" +
          std::to_string(attempts) + " attempts; readers lag)");
    }
  }
}

Status RawWriter::Dispose(const std::string& key) {
  gamatr_bus_Envelope s;
  std::memset(&s, 0, sizeof s);
  s.key = const_cast<char*>(key.c_str());
  s.schema = const_cast<char*>("");
  dds_return_t rc = dds_dispose(writer_.get(), &s);
  if (rc != DDS_RETCODE_OK)
    return Status::Unavailable(topic_ + ": dispose failed: " + DdsError(rc));
  return Status::Ok();
}

int RawWriter::Matched() const {
  dds_publication_matched_status_t st;
  if (dds_get_publication_matched_status(writer_.get(), &st) != DDS_RETCODE_OK)
    return 0;
  return static_cast<int>(st.current_count);
}

std::vector<std::string> RawWriter::MatchedNames() const {
  std::vector<std::string> names;
  std::vector<dds_instance_handle_t> handles(64);
  dds_return_t n;
  for (;;) {
    n = dds_get_matched_subscriptions(writer_.get(), handles.data(),
                                      handles.size());
    if (n < 0) return names;
    if (static_cast<size_t>(n) <= handles.size()) break;
    handles.resize(static_cast<size_t>(n));  // more matched than room: again
  }
  for (dds_return_t i = 0; i < n; ++i) {
    dds_builtintopic_endpoint_t* ep =
        dds_get_matched_subscription_data(writer_.get(), handles[i]);
    if (ep == nullptr) continue;  // unmatched meanwhile
    void* data = nullptr;
    size_t size = 0;
    std::string name;
    if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &data, &size) &&
        data != nullptr) {
      name.assign(static_cast<const char*>(data), size);
    }
    dds_free(data);
    dds_builtintopic_free_endpoint(ep);
    names.push_back(std::move(name));
  }
  return names;
}

bool RawWriter::WaitMatched(int n, double timeout_s) const {
  return WaitUntil([&] { return Matched() >= n; }, timeout_s);
}

int RawWriter::MatchedNamed(const std::string& name_prefix) const {
  int k = 0;
  for (const auto& name : MatchedNames())
    k += name.compare(0, name_prefix.size(), name_prefix) == 0;
  return k;
}

bool RawWriter::WaitMatchedNamed(const std::string& name_prefix, int n,
                                 double timeout_s) const {
  return WaitUntil(
      [&] {
        // Reading the matched status first resets the WaitSet's trigger; a
        // reader that matches after the names were read sets it again.
        return Matched() >= n && MatchedNamed(name_prefix) >= n;
      },
      timeout_s);
}

bool RawWriter::WaitUntil(const std::function<bool()>& done,
                          double timeout_s) const {
  const double deadline = MonotonicSeconds() + timeout_s;
  for (;;) {
    if (done()) return true;
    double left = deadline - MonotonicSeconds();
    if (left <= 0) return false;
    if (dds_waitset_wait(waitset_.get(), nullptr, 0, ToDuration(left)) < 0)
      return false;  // a deleted writer: nothing will match
  }
}

Status RawWriter::WaitForAcks(double timeout_s) const {
  dds_return_t rc = dds_wait_for_acks(writer_.get(), ToDuration(timeout_s));
  if (rc == DDS_RETCODE_TIMEOUT)
    return Status::Timeout(topic_ + ": readers did not acknowledge in time");
  if (rc != DDS_RETCODE_OK)
    return Status::Unavailable(topic_ + ": wait for acks: " + DdsError(rc));
  return Status::Ok();
}

Status RawReader::Open(Participant& p, const std::string& base,
                       const ReaderOptions& options) {
  dds_entity_t topic;
  GAMATR_RETURN_IF_ERROR(p.GetTopic(base, &topic));
  const TopicInfo* info = FindTopic(base);
  dds_qos_t* q = MakeQos(info->qos, p.options().qos);
  const std::string& name = p.options().endpoint_name;
  if (!name.empty()) dds_qset_userdata(q, name.data(), name.size());
  if (options.ignore_own) dds_qset_ignorelocal(q, DDS_IGNORELOCAL_PARTICIPANT);
  dds_history_kind_t kind;
  int32_t depth = 0;
  if (options.min_depth > 0 && dds_qget_history(q, &kind, &depth) &&
      kind == DDS_HISTORY_KEEP_LAST && depth < options.min_depth) {
    // History is not a requested/offered policy: a deeper reader matches.
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, options.min_depth);
  }
  dds_entity_t r = dds_create_reader(p.handle(), topic, q, nullptr);
  dds_delete_qos(q);
  if (r < 0) return Status::Unavailable("reader " + base + ": " + DdsError(r));
  reader_ = Entity(r);
  topic_ = p.TopicName(base);
  auto failed = [&](const char* what, dds_return_t rc) {
    return Status::Unavailable("reader " + base + ": " + what + ": " +
                               DdsError(rc));
  };
  const dds_entity_t cond = dds_create_readcondition(r, DDS_ANY_STATE);
  if (cond < 0) return failed("read condition", cond);
  cond_ = Entity(cond);
  const dds_entity_t ws = dds_create_waitset(p.handle());
  if (ws < 0) return failed("waitset", ws);
  waitset_ = Entity(ws);
  dds_return_t rc = dds_waitset_attach(waitset_.get(), cond_.get(), r);
  if (rc != DDS_RETCODE_OK) return failed("waitset attach", rc);
  rc = dds_set_status_mask(r, DDS_LIVELINESS_CHANGED_STATUS);
  if (rc != DDS_RETCODE_OK) return failed("status mask", rc);
  const dds_entity_t sws = dds_create_waitset(p.handle());
  if (sws < 0) return failed("status waitset", sws);
  status_waitset_ = Entity(sws);
  rc = dds_waitset_attach(status_waitset_.get(), r, r);
  if (rc != DDS_RETCODE_OK) return failed("status waitset attach", rc);
  return Status::Ok();
}

struct RawReader::Samples {
  static constexpr int kMax = 64;
  gamatr_bus_Envelope env[kMax];
  Samples() { std::memset(env, 0, sizeof env); }
  ~Samples() {
    for (auto& e : env)
      dds_sample_free(&e, &gamatr_bus_Envelope_desc, DDS_FREE_CONTENTS);
  }
};

RawReader::RawReader() : samples_(std::make_unique<Samples>()) {}
RawReader::~RawReader() = default;

Status RawReader::TakeEach(const std::function<void(const RawView&)>& visit,
                           double timeout_s) {
  constexpr int kMax = Samples::kMax;
  bool waited = false, any = false;
  for (;;) {
    // Into the reader's own samples (no loan to return): Cyclone reuses
    // their members' memory.
    void* samples[kMax];
    for (int i = 0; i < kMax; ++i) samples[i] = &samples_->env[i];
    dds_sample_info_t infos[kMax];
    dds_return_t n = dds_take(reader_.get(), samples, infos, kMax, kMax);
    if (n < 0)
      return Status::Unavailable(topic_ + ": take failed: " + DdsError(n));
    for (int i = 0; i < n; ++i) {
      const auto* env = static_cast<const gamatr_bus_Envelope*>(samples[i]);
      RawView v;
      v.key = env->key ? env->key : "";
      v.valid = infos[i].valid_data;
      v.source_time_ns = infos[i].source_timestamp;
      v.publication = infos[i].publication_handle;
      switch (infos[i].instance_state) {
        case DDS_IST_ALIVE:
          v.state = InstanceState::kAlive;
          break;
        case DDS_IST_NOT_ALIVE_DISPOSED:
          v.state = InstanceState::kDisposed;
          break;
        default:
          v.state = InstanceState::kNoWriters;
          break;
      }
      if (v.valid) {
        v.schema = env->schema ? env->schema : "";
        v.version = env->version;
        v.hash = env->payload_hash;
        v.payload = env->payload._buffer;
        v.payload_size = env->payload._length;
      }
      visit(v);
    }
    if (n > 0) any = true;
    if (n == kMax) continue;  // more may be waiting
    if (any || waited || timeout_s == 0) return Status::Ok();
    dds_return_t w =
        dds_waitset_wait(waitset_.get(), nullptr, 0, ToDuration(timeout_s));
    if (w < 0)
      return Status::Unavailable(topic_ + ": wait failed: " + DdsError(w));
    waited = true;
  }
}

namespace {
void OnDataAvailable(dds_entity_t, void* arg) {
  (*static_cast<std::function<void()>*>(arg))();
}
}  // namespace

Status RawReader::SetOnData(std::function<void()> on_data) {
  if (!reader_) return Status::FailedPrecondition("reader: not open");
  if (on_data_)
    return Status::FailedPrecondition(topic_ + ": listener already set");
  on_data_ = std::make_unique<std::function<void()>>(std::move(on_data));
  dds_listener_t* l = dds_create_listener(on_data_.get());
  dds_lset_data_available(l, OnDataAvailable);
  const dds_return_t rc = dds_set_listener(reader_.get(), l);
  dds_delete_listener(l);
  if (rc != DDS_RETCODE_OK)
    return Status::Unavailable(topic_ + ": set listener: " + DdsError(rc));
  // Samples that came before the listener raise no event: take them now.
  (*on_data_)();
  return Status::Ok();
}

Status RawReader::Take(std::vector<RawSample>* out, double timeout_s) {
  return TakeEach(
      [&](const RawView& v) {
        RawSample s;
        s.key = v.key;
        s.schema = v.schema;
        s.version = v.version;
        s.hash = v.hash;
        if (v.payload)
          s.payload.assign(reinterpret_cast<const char*>(v.payload),
                           v.payload_size);
        s.valid = v.valid;
        s.state = v.state;
        s.source_time_ns = v.source_time_ns;
        s.publication = v.publication;
        out->push_back(std::move(s));
      },
      timeout_s);
}

int RawReader::Matched() const {
  dds_subscription_matched_status_t st;
  if (dds_get_subscription_matched_status(reader_.get(), &st) != DDS_RETCODE_OK)
    return 0;
  return static_cast<int>(st.current_count);
}

LivelinessInfo RawReader::Liveliness() const {
  dds_liveliness_changed_status_t st;
  LivelinessInfo li;
  if (dds_get_liveliness_changed_status(reader_.get(), &st) == DDS_RETCODE_OK) {
    li.alive = st.alive_count;
    li.not_alive = st.not_alive_count;
  }
  return li;
}

bool RawReader::WaitAlive(uint32_t alive, double timeout_s) const {
  const double deadline = MonotonicSeconds() + timeout_s;
  for (;;) {
    // Reading the status also resets its trigger.
    if (Liveliness().alive == alive) return true;
    double left = deadline - MonotonicSeconds();
    if (left <= 0) return false;
    if (dds_waitset_wait(status_waitset_.get(), nullptr, 0, ToDuration(left)) <
        0)
      return false;  // a deleted reader: the status will not change
  }
}

void LogRejected(const std::string& topic, const std::string& why) {
  static std::mutex mu;
  static std::map<std::string, std::pair<double, uint64_t>>
      last;  // time, suppressed
  std::lock_guard<std::mutex> lock(mu);
  auto& [t, suppressed] = last[topic];
  double now = MonotonicSeconds();
  if (now - t >= 1.0) {
    spdlog::warn("bus: {}: dropped a sample: {}{}", topic, why,
                 suppressed ? " (+" + std::to_string(suppressed) +
                                  " more since last report)"
                            : "");
    t = now;
    suppressed = 0;
  } else {
    ++suppressed;
  }
}

uint64_t WeightsChecksum(const google::protobuf::Message& m) {
  const auto* w = dynamic_cast<const msg::PolicyWeights*>(&m);
  XXH64_state_t* st = XXH64_createState();
  XXH64_reset(st, 0);
  if (w) {
    for (const auto& t : w->tensors()) {
      XXH64_update(st, t.name().data(), t.name().size());
      for (int64_t d : t.shape()) XXH64_update(st, &d, sizeof d);
      XXH64_update(st, t.data().data(), sizeof(float) * t.data().size());
    }
  }
  uint64_t h = XXH64_digest(st);
  XXH64_freeState(st);
  return h;
}

namespace {

Status CheckTrajectory(const msg::TrajectorySegment& s) {
  const uint64_t steps = static_cast<uint64_t>(s.num_steps()) * s.num_envs();
  auto bad = [](const std::string& f) {
    return Status::InvalidArgument("trajectory." + f +
                                   ": size inconsistent with the shape");
  };
  if (s.num_steps() == 0 || s.num_envs() == 0 || s.num_gus() == 0 ||
      s.obs_dim() == 0) {
    return Status::InvalidArgument("trajectory: empty shape");
  }
  if (s.num_steps() > 100000 || s.num_envs() > 100000 || s.num_gus() > 65535 ||
      s.obs_dim() > 1000000) {
    return Status::InvalidArgument("trajectory: implausible shape");
  }
  if (s.env_ids_size() != static_cast<int>(s.num_envs())) return bad("env_ids");
  if (static_cast<uint64_t>(s.obs_size()) != steps * s.obs_dim())
    return bad("obs");
  if (static_cast<uint64_t>(s.vel_size()) != steps * 3) return bad("vel");
  if (s.pairing().size() != steps * s.num_gus()) return bad("pairing");
  if (s.allowed().size() != steps * s.num_gus()) return bad("allowed");
  if (s.count_lo().size() != steps * 2) return bad("count_lo");
  if (s.count_hi().size() != steps * 2) return bad("count_hi");
  if (s.power().size() != steps) return bad("power");
  if (s.bandwidth().size() != steps) return bad("bandwidth");
  if (static_cast<uint64_t>(s.logp_size()) != steps) return bad("logp");
  if (static_cast<uint64_t>(s.reward_size()) != steps) return bad("reward");
  if (static_cast<uint64_t>(s.mean_rate_size()) != steps)
    return bad("mean_rate");
  if (static_cast<uint64_t>(s.std_rate_size()) != steps) return bad("std_rate");
  if (s.done().size() != steps) return bad("done");
  if (s.final() && static_cast<uint64_t>(s.final_obs_size()) !=
                       static_cast<uint64_t>(s.num_envs()) * s.obs_dim()) {
    return bad("final_obs");
  }
  return Status::Ok();
}

Status CheckWeights(const msg::PolicyWeights& w) {
  for (const auto& t : w.tensors()) {
    // At most 2^26 elements in all (the product checked before it can
    // overflow).
    constexpr int64_t kMaxElements = int64_t{1} << 26;
    int64_t n = 1;
    for (int64_t d : t.shape()) {
      if (d < 0 || (d > 0 && n > kMaxElements / d))
        return Status::InvalidArgument("weights." + t.name() + ": bad shape");
      n *= d;
    }
    if (n != t.data_size()) {
      return Status::InvalidArgument("weights." + t.name() +
                                     ": data size inconsistent with shape");
    }
  }
  if (WeightsChecksum(w) != w.checksum()) {
    return Status::InvalidArgument("weights: checksum mismatch");
  }
  return Status::Ok();
}

Status CheckTrace(const msg::EpisodeTrace& t) {
  if (t.uav_xyz_size() % 3 != 0)
    return Status::InvalidArgument("trace.uav_xyz: not 3 per step");
  const uint64_t steps = static_cast<uint64_t>(t.uav_xyz_size()) / 3;
  if (static_cast<uint64_t>(t.gu_xy_size()) != steps * t.num_gus() * 2)
    return Status::InvalidArgument("trace.gu_xy: not steps x num_gus x 2");
  for (const auto* list : {&t.pairing_start(), &t.pairing_end()}) {
    for (uint32_t g : *list)
      if (g >= t.num_gus())
        return Status::InvalidArgument("trace.pairing: GU index >= num_gus");
  }
  return Status::Ok();
}

Status CheckPairing(const msg::PairingBroadcast& b) {
  for (const auto& e : b.envs()) {
    if (!std::isfinite(e.x()) || !std::isfinite(e.y()) ||
        !std::isfinite(e.z())) {
      return Status::InvalidArgument("pairing: position not finite");
    }
    for (int i = 1; i < e.gus_size(); ++i) {
      if (e.gus(i) <= e.gus(i - 1))
        return Status::InvalidArgument("pairing: GU indices not ascending");
    }
  }
  return Status::Ok();
}

}  // namespace

uint64_t PayloadHash(const void* data, size_t size) {
  return XXH3_64bits(data, size);
}

const std::vector<RejectReason>& RejectReasons() {
  static const std::vector<RejectReason> k = {
      {Reject::kSchema, "schema"},
      {Reject::kVersion, "version"},
      {Reject::kChecksum, "checksum"},
      {Reject::kBytes, "bytes"},
      {Reject::kInconsistent, "inconsistent"},
  };
  return k;
}

uint64_t RejectCounts::of(Reject r) const {
  switch (r) {
    case Reject::kNone:
      return 0;
    case Reject::kSchema:
      return bad_schema;
    case Reject::kVersion:
      return bad_version;
    case Reject::kChecksum:
      return bad_checksum;
    case Reject::kBytes:
      return bad_bytes;
    case Reject::kInconsistent:
      return inconsistent;
  }
  return 0;
}

Reject DecodePayload(const std::string& schema, uint32_t version, uint64_t hash,
                     const void* payload, size_t size,
                     google::protobuf::Message* m, std::string* why) {
  if (m->GetDescriptor()->full_name() != schema) {
    *why = "unknown schema '" + schema + "'";
    return Reject::kSchema;
  }
  if (version != kSchemaVersion) {
    *why = "schema version " + std::to_string(version);
    return Reject::kVersion;
  }
  if (PayloadHash(payload, size) != hash) {
    *why = "payload hash mismatch (" + std::to_string(size) + " bytes)";
    return Reject::kChecksum;
  }
  if (size > static_cast<size_t>(INT32_MAX) ||
      !m->ParseFromArray(payload, static_cast<int>(size))) {
    *why = "payload does not parse";
    return Reject::kBytes;
  }
  const Status c = CheckMessage(*m);
  if (!c.ok()) {
    *why = c.message();
    return Reject::kInconsistent;
  }
  return Reject::kNone;
}

void CountReject(Reject r, RejectCounts* c) {
  switch (r) {
    case Reject::kNone:
      break;
    case Reject::kSchema:
      ++c->bad_schema;
      break;
    case Reject::kVersion:
      ++c->bad_version;
      break;
    case Reject::kChecksum:
      ++c->bad_checksum;
      break;
    case Reject::kBytes:
      ++c->bad_bytes;
      break;
    case Reject::kInconsistent:
      ++c->inconsistent;
      break;
  }
}

Status CheckMessage(const google::protobuf::Message& m) {
  if (const auto* t = dynamic_cast<const msg::TrajectorySegment*>(&m))
    return CheckTrajectory(*t);
  if (const auto* w = dynamic_cast<const msg::PolicyWeights*>(&m))
    return CheckWeights(*w);
  if (const auto* p = dynamic_cast<const msg::PairingBroadcast*>(&m))
    return CheckPairing(*p);
  if (const auto* x = dynamic_cast<const msg::Metric*>(&m)) {
    if (x->name().empty()) return Status::InvalidArgument("metric: empty name");
  }
  if (const auto* c = dynamic_cast<const msg::Control*>(&m)) {
    if (!msg::Control::Kind_IsValid(c->kind()))
      return Status::InvalidArgument("control: unknown kind " +
                                     std::to_string(c->kind()));
  }
  if (const auto* h = dynamic_cast<const msg::Hello*>(&m)) {
    if (h->instance().empty())
      return Status::InvalidArgument("hello: empty instance");
  }
  if (const auto* t = dynamic_cast<const msg::EpisodeTrace*>(&m))
    return CheckTrace(*t);
  return Status::Ok();
}

}  // namespace gamatr::bus
