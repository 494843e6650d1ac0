// The message bus: RAII handles over Cyclone DDS's C API and typed publish /
// subscribe of protobuf messages inside the keyed Envelope topic type.
//
//   Participant p;  GAMATR_RETURN_IF_ERROR(Participant::Open(opts, &p));
//   Writer<msg::Metric> w;  w.Open(p, kMetricsTopic);
//   w.Publish("learner/reward", metric);
//   Reader<msg::Metric> r;  r.Open(p, kMetricsTopic);
//   std::vector<Sample<msg::Metric>> got;  r.Take(&got, 1.0);
//
// A run is isolated by its DDS domain id and topic prefix. Receivers never
// crash on bad input: a sample whose schema name or version is unknown,
// whose bytes do not parse, or that fails its message's consistency check is
// dropped, counted (rejected()) and logged at most once per second per
// topic. Receiving waits on a WaitSet with a timeout; nothing sleep-polls.
//
// Thread safety: a Participant may be shared by threads; each Writer or
// Reader must be used by one thread at a time.
#ifndef GAMATR_BUS_BUS_H_
#define GAMATR_BUS_BUS_H_

#include <dds/dds.h>
#include <google/protobuf/message.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bus/domain.h"
#include "bus/qos.h"
#include "bus/topics.h"
#include "common/status.h"

namespace gamatr::bus {

struct BusOptions {
  uint32_t domain_id = 0;  // 0..kMaxDomainId
  // Cyclone configuration: XML text, "file://..." URI, "loopback" (the
  // shipped loopback-only config, built in), or empty for the process
  // environment (CYCLONEDDS_URI) / Cyclone defaults.
  std::string config = "loopback";
  std::string topic_prefix = "gamatr";  // letters, digits, '_'
  // DDS Security: a credentials directory (bus/security.h), or empty for
  // none. A secured participant talks only to participants whose identity
  // the same CA signed, within what its permissions allow.
  std::string security_dir;
  // A name every reader of this participant carries in its user data (at
  // most 256 bytes), so that a writer can tell which process's readers it
  // has matched (RawWriter::MatchedNames); empty for none. A sim sets its
  // instance id: its group waits for its members' pairing readers, not for
  // any reader (a recorder, another worker's sims).
  std::string endpoint_name;
  QosOptions qos;
  Status Validate() const;
};

// The built-in loopback-only configuration (deploy/cyclonedds-loopback.xml).
const char* LoopbackConfig();

// An owned DDS entity handle; deletes the entity (and its children).
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t e) : e_(e) {}
  ~Entity() { Reset(); }
  Entity(Entity&& o) noexcept : e_(o.e_) { o.e_ = 0; }
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      Reset();
      e_ = o.e_;
      o.e_ = 0;
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  dds_entity_t get() const { return e_; }
  explicit operator bool() const { return e_ > 0; }
  void Reset();

 private:
  dds_entity_t e_ = 0;
};

// Formats a DDS return code.
std::string DdsError(dds_return_t rc);

class Participant {
 public:
  Participant() = default;
  static Status Open(const BusOptions& options, Participant* out);
  dds_entity_t handle() const { return participant_.get(); }
  const BusOptions& options() const { return options_; }
  std::string TopicName(const std::string& base) const;
  // A topic of this participant (created once, shared by writers/readers).
  Status GetTopic(const std::string& base, dds_entity_t* topic);

 private:
  BusOptions options_;
  std::shared_ptr<Entity> domain_;  // set when this participant created it
  Entity participant_;
  std::vector<std::pair<std::string, std::shared_ptr<Entity>>> topics_;
};

// Why a received sample was dropped. kNone: it was not.
enum class Reject {
  kNone,
  kSchema,
  kVersion,
  kChecksum,
  kBytes,
  kInconsistent
};

// Per-topic counts of samples dropped on receipt.
struct RejectCounts {
  uint64_t bad_schema = 0;    // unknown schema name
  uint64_t bad_version = 0;   // unknown schema version
  uint64_t bad_checksum = 0;  // payload bytes differ from the writer's hash
  uint64_t bad_bytes = 0;     // payload does not parse
  uint64_t inconsistent = 0;  // parsed, but sizes / fields inconsistent
  uint64_t total() const {
    return bad_schema + bad_version + bad_checksum + bad_bytes + inconsistent;
  }
  uint64_t of(Reject r) const;
};

// The reasons in order with their label (the `reason` label of the
// rejected_messages metric): schema, version, checksum, bytes, inconsistent.
struct RejectReason {
  Reject reason;
  const char* label;
};
const std::vector<RejectReason>& RejectReasons();

// The hash of a payload (XXH3-64) the writer puts in the envelope.
uint64_t PayloadHash(const void* data, size_t size);

enum class InstanceState { kAlive, kDisposed, kNoWriters };

// Untyped envelope writer / reader; the typed templates below wrap them.
class RawWriter {
 public:
  Status Open(Participant& p, const std::string& topic);
  // Writes, retrying while the reliable protocol applies back-pressure,
  // until `timeout_s` (< 0: forever); Timeout status if it never went out.
  Status Write(const std::string& key, const std::string& schema,
               uint32_t version, const std::string& payload, double timeout_s);
  // Write with the envelope's payload hash given, not computed (fault
  // injection).
  Status WriteWithHash(const std::string& key, const std::string& schema,
                       uint32_t version, uint64_t hash,
                       const std::string& payload, double timeout_s);
  // Disposes the instance of `key` (readers see kDisposed).
  Status Dispose(const std::string& key);
  // Matched readers now.
  int Matched() const;
  // The endpoint names (BusOptions::endpoint_name) of the readers matched
  // now, one per reader; "" for a reader without one.
  std::vector<std::string> MatchedNames() const;
  // How many of the readers matched now have an endpoint name beginning
  // with `name_prefix`.
  int MatchedNamed(const std::string& name_prefix) const;
  // Waits until at least n readers match or the timeout passes.
  bool WaitMatched(int n, double timeout_s) const;
  // Waits until at least n readers whose endpoint name begins with
  // `name_prefix` match or the timeout passes.
  bool WaitMatchedNamed(const std::string& name_prefix, int n,
                        double timeout_s) const;
  // Waits until every matched reliable reader has acknowledged every sample
  // written so far; Timeout status if that does not happen in timeout_s.
  Status WaitForAcks(double timeout_s) const;
  const std::string& topic() const { return topic_; }

 private:
  // Waits on the writer's matched status until `done` holds; false on
  // timeout or a deleted writer.
  bool WaitUntil(const std::function<bool()>& done, double timeout_s) const;
  Entity writer_;
  Entity waitset_;
  std::string topic_;
};

struct RawSample {
  std::string key;
  std::string schema;
  uint32_t version = 0;
  uint64_t hash = 0;  // the envelope's payload hash
  std::string payload;
  bool valid = false;  // false: an instance-state notification
  InstanceState state = InstanceState::kAlive;
  int64_t source_time_ns = 0;
  uint64_t publication = 0;  // writer handle
};

struct LivelinessInfo {
  uint32_t alive = 0;
  uint32_t not_alive = 0;
};

// A received sample seen in place (valid during the visitor call only).
struct RawView {
  const char* key = "";
  const char* schema = "";
  uint32_t version = 0;
  uint64_t hash = 0;  // the envelope's payload hash
  const uint8_t* payload = nullptr;
  size_t payload_size = 0;
  bool valid = false;
  InstanceState state = InstanceState::kAlive;
  int64_t source_time_ns = 0;
  uint64_t publication = 0;
};

struct ReaderOptions {
  // Do not match this participant's own writers of the topic (DDS
  // ignore-local): its own samples are not delivered back to it.
  bool ignore_own = false;
  // Keep at least this many samples per instance in the reader's cache
  // (a keep-last class's depth is raised to it; keep-all stays keep-all),
  // so that a reader that takes late still gets every sample of a
  // keep-last topic; 0: the class's depth. A recorder sets it.
  int min_depth = 0;
};

class RawReader {
 public:
  RawReader();
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;
  Status Open(Participant& p, const std::string& topic,
              const ReaderOptions& options = {});
  // Waits up to timeout_s for data, then calls `visit` for everything
  // available, in place (no copy of the payload).
  Status TakeEach(const std::function<void(const RawView&)>& visit,
                  double timeout_s);
  // The same, copying into RawSamples.
  Status Take(std::vector<RawSample>* out, double timeout_s);
  int Matched() const;
  LivelinessInfo Liveliness() const;
  // Waits (on a WaitSet) until `alive` writers are alive; false on timeout.
  bool WaitAlive(uint32_t alive, double timeout_s) const;
  const std::string& topic() const { return topic_; }
  // The read condition (any sample state), to attach to other WaitSets.
  dds_entity_t condition() const { return cond_.get(); }
  // Listener mode: from now on `on_data` runs on Cyclone's receive thread
  // each time samples arrive (data available), and takes them itself
  // (TakeEach with timeout 0); the reader must then be used from `on_data`
  // only. It saves the wake-up of a thread waiting on a WaitSet where the
  // reply can be made in the callback (bench/bus.sh: ping / pong
  // --listener); work that cannot run on the receive thread gains nothing.
  Status SetOnData(std::function<void()> on_data);

 private:
  // The samples TakeEach has Cyclone deserialise into, kept from one take
  // to the next: their key, schema and payload buffers are reallocated only
  // when a sample needs more room, so a steady stream takes without
  // allocating.
  struct Samples;
  std::unique_ptr<Samples> samples_;
  std::unique_ptr<std::function<void()>> on_data_;  // outlives reader_
  Entity reader_;
  Entity waitset_;
  Entity cond_;
  Entity status_waitset_;  // the reader's liveliness-changed status
  std::string topic_;
};

// Rate-limited warning for dropped samples (one line per topic per second).
void LogRejected(const std::string& topic, const std::string& why);

// Consistency checks of received messages; the default accepts.
Status CheckMessage(const google::protobuf::Message& m);

// Why a received envelope was rejected.
// The decoder of every received envelope: its schema name and version
// against *m's, the payload against the envelope's hash, then the payload
// parsed into *m and CheckMessage. On a reject, *why says what was wrong.
// Any bytes are safe input.
Reject DecodePayload(const std::string& schema, uint32_t version, uint64_t hash,
                     const void* payload, size_t size,
                     google::protobuf::Message* m, std::string* why);
// Counts `r` in `c` (kNone is not counted).
void CountReject(Reject r, RejectCounts* c);

template <typename T>
struct Sample {
  std::string key;
  bool valid = false;
  InstanceState state = InstanceState::kAlive;
  int64_t source_time_ns = 0;
  uint64_t publication = 0;
  T msg;
};

template <typename T>
class Writer {
 public:
  Status Open(Participant& p, const std::string& topic) {
    return raw_.Open(p, topic);
  }
  Status Publish(const std::string& key, const T& msg,
                 double timeout_s = 10.0) {
    buffer_.resize(msg.ByteSizeLong());
    if (!msg.SerializeToArray(buffer_.data(),
                              static_cast<int>(buffer_.size()))) {
      return Status::Internal(raw_.topic() + ": cannot serialise " +
                              T::descriptor()->full_name());
    }
    return raw_.Write(key, T::descriptor()->full_name(), kSchemaVersion,
                      buffer_, timeout_s);
  }
  Status Dispose(const std::string& key) { return raw_.Dispose(key); }
  int Matched() const { return raw_.Matched(); }
  bool WaitMatched(int n, double timeout_s) const {
    return raw_.WaitMatched(n, timeout_s);
  }
  RawWriter& raw() { return raw_; }

 private:
  RawWriter raw_;
  std::string buffer_;  // reused serialisation buffer
};

template <typename T>
class Reader {
 public:
  Status Open(Participant& p, const std::string& topic) {
    return raw_.Open(p, topic);
  }
  // Appends the samples received within timeout_s (valid ones parsed,
  // instance notifications with valid = false); rejects are counted.
  Status Take(std::vector<Sample<T>>* out, double timeout_s) {
    return raw_.TakeEach(
        [&](const RawView& r) {
          Sample<T> s;
          s.key = r.key;
          s.valid = r.valid;
          s.state = r.state;
          s.source_time_ns = r.source_time_ns;
          s.publication = r.publication;
          if (r.valid) {
            std::string why;
            const Reject rj =
                DecodePayload(r.schema, r.version, r.hash, r.payload,
                              r.payload_size, &s.msg, &why);
            if (rj != Reject::kNone) {
              CountReject(rj, &rejected_);
              LogRejected(raw_.topic(), why);
              return;
            }
          }
          out->push_back(std::move(s));
        },
        timeout_s);
  }
  const RejectCounts& rejected() const { return rejected_; }
  // Listener mode (RawReader::SetOnData): `on_data` calls Take(out, 0).
  Status SetOnData(std::function<void()> on_data) {
    return raw_.SetOnData(std::move(on_data));
  }
  int Matched() const { return raw_.Matched(); }
  LivelinessInfo Liveliness() const { return raw_.Liveliness(); }
  bool WaitAlive(uint32_t alive, double timeout_s) const {
    return raw_.WaitAlive(alive, timeout_s);
  }

 private:
  RawReader raw_;
  RejectCounts rejected_;
};

// XXH64 of a PolicyWeights' tensors (names, shapes, data bytes).
uint64_t WeightsChecksum(const google::protobuf::Message& weights);

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_BUS_H_
