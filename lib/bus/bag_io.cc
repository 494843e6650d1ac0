#include "bus/bag_io.h"

#include <algorithm>
#include <chrono>
#include <set>
#include <thread>

#include "common/clock.h"

namespace gamatr::bus {

namespace {

// Samples per instance a recorder's reader keeps until it takes them.
constexpr int kRecorderDepth = 256;

dds_duration_t Duration(double s) {
  return s <= 0 ? 0 : static_cast<dds_duration_t>(s * 1e9);
}

}  // namespace

// ---- recorder -----------------------------------------------------------

Status BagRecorder::Start(Participant& p, const std::string& path,
                          const RecordOptions& options,
                          std::unique_ptr<BagRecorder>* out) {
  std::vector<std::string> names = options.topics;
  if (names.empty())
    for (const auto& t : AllTopics()) names.push_back(t.name);
  std::vector<BagTopic> topics;
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (!seen.insert(n).second)
      return Status::InvalidArgument("topics: '" + n + "' given twice");
    BagTopic t;
    GAMATR_RETURN_IF_ERROR(TopicForBag(n, &t));
    topics.push_back(std::move(t));
  }
  std::unique_ptr<BagRecorder> r(new BagRecorder());
  const dds_entity_t ws = dds_create_waitset(p.handle());
  if (ws < 0) return Status::Unavailable("recorder: waitset: " + DdsError(ws));
  r->waitset_ = Entity(ws);
  for (const std::string& n : names) {
    auto reader = std::make_unique<RawReader>();
    // The keep-last classes (weights and control keep 1 per key) would
    // overwrite a sample the recorder has not taken yet when it falls
    // behind (a commit, a loaded machine): keep 256 per key.
    ReaderOptions ro;
    ro.min_depth = kRecorderDepth;
    GAMATR_RETURN_IF_ERROR(reader->Open(p, n, ro));
    const dds_return_t rc =
        dds_waitset_attach(r->waitset_.get(), reader->condition(), 0);
    if (rc != DDS_RETCODE_OK)
      return Status::Unavailable("recorder: attach " + n + ": " + DdsError(rc));
    r->readers_.push_back(std::move(reader));
    r->counts_[n];
  }
  r->names_ = names;
  std::map<std::string, std::string> meta = options.metadata;
  meta["domain"] = std::to_string(p.options().domain_id);
  meta["prefix"] = p.options().topic_prefix;
  meta["started_ns"] = std::to_string(WallNanos());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ",") + n;
  meta["topics"] = list;
  meta["host"] = HostName();
  GAMATR_RETURN_IF_ERROR(
      BagWriter::Create(path, options.bag, topics, meta, &r->bag_));
  *out = std::move(r);
  return Status::Ok();
}

BagRecorder::~BagRecorder() {
  if (!closed_ && bag_) Close();
}

// Takes what every reader holds, then writes it ordered by the writers'
// source times (stable: a writer's samples keep their order), so that the
// rows of one take follow the order in which they were sent, across topics
// (on one host the processes share a clock), rather than the order of the
// readers. All rows of a take get its receive time.
Status BagRecorder::TakeAll() {
  take_.clear();
  const int64_t now = WallNanos();
  for (size_t i = 0; i < readers_.size(); ++i) {
    const std::string& name = names_[i];
    TopicCounts& c = counts_[name];
    GAMATR_RETURN_IF_ERROR(readers_[i]->TakeEach(
        [&](const RawView& v) {
          take_.emplace_back();
          BagMessage& m = take_.back();
          m.topic = name;
          m.recv_ns = now;
          m.source_ns = v.source_time_ns;
          m.writer = v.publication;
          m.key = v.key;
          m.state = v.valid ? InstanceState::kAlive : v.state;
          if (v.valid) {
            m.schema = v.schema;
            m.version = v.version;
            m.hash = v.hash;
            if (v.payload_size)
              m.payload.assign(reinterpret_cast<const char*>(v.payload),
                               v.payload_size);
            ++c.samples;
            c.bytes += static_cast<int64_t>(v.payload_size);
          } else {
            ++c.notifications;
          }
        },
        0));
  }
  std::stable_sort(take_.begin(), take_.end(),
                   [](const BagMessage& a, const BagMessage& b) {
                     return a.source_ns < b.source_ns;
                   });
  for (const BagMessage& m : take_) GAMATR_RETURN_IF_ERROR(bag_->Write(m));
  take_.clear();
  return Status::Ok();
}

Status BagRecorder::Poll(double timeout_s) {
  if (closed_) return Status::FailedPrecondition("recorder: closed");
  const dds_return_t w =
      dds_waitset_wait(waitset_.get(), nullptr, 0, Duration(timeout_s));
  if (w < 0) return Status::Unavailable("recorder: wait: " + DdsError(w));
  return TakeAll();
}

Status BagRecorder::Close() {
  if (closed_) return Status::Ok();
  closed_ = true;
  Status s = TakeAll();
  Status c = bag_->Close();
  return s.ok() ? c : s;
}

// ---- player -------------------------------------------------------------

Status PlayOptions::Validate() const {
  if (!(rate >= 0))
    return Status::InvalidArgument(
        "rate: must be >= 0 (0: as fast as "
        "possible)");
  if (loops < 1) return Status::InvalidArgument("loops: must be >= 1");
  if (wait_readers < 0)
    return Status::InvalidArgument("wait_readers: must be >= 0");
  return Status::Ok();
}

namespace {

// The writers of a playback: one per (topic, recorded writer).
class PlayWriters {
 public:
  explicit PlayWriters(Participant* p) : p_(p) {}
  Status Get(const std::string& topic, uint64_t writer, RawWriter** out) {
    auto& w = writers_[{topic, writer}];
    if (!w) {
      w = std::make_unique<RawWriter>();
      GAMATR_RETURN_IF_ERROR(w->Open(*p_, topic));
    }
    *out = w.get();
    return Status::Ok();
  }
  // Deletes the writer (its readers see its instances lose their writer).
  void Drop(const std::string& topic, uint64_t writer) {
    writers_.erase({topic, writer});
  }
  Status Drain(double timeout_s) {
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration<double>(timeout_s);
    for (auto& [k, w] : writers_) {
      const double left = std::chrono::duration<double>(
                              until - std::chrono::steady_clock::now())
                              .count();
      if (w->Matched() > 0)
        GAMATR_RETURN_IF_ERROR(w->WaitForAcks(std::max(0.0, left)));
    }
    return Status::Ok();
  }

 private:
  Participant* p_;
  std::map<std::pair<std::string, uint64_t>, std::unique_ptr<RawWriter>>
      writers_;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace

Status PlayBag(Participant& p, BagReader& bag, const PlayOptions& options,
               const std::function<bool()>& stopped, PlayStats* stats) {
  auto stop_now = [&] { return stopped && stopped(); };
  GAMATR_RETURN_IF_ERROR(options.Validate());
  std::set<std::string> play;
  for (const auto& t : bag.topics()) {
    if (!options.topics.empty() &&
        std::find(options.topics.begin(), options.topics.end(), t.name) ==
            options.topics.end())
      continue;
    const TopicInfo* info = FindTopic(t.name);
    if (!info) continue;  // counted per row below
    if (t.qos != QosClassName(info->qos))
      return Status::FailedPrecondition(
          "topic " + t.name + ": recorded with QoS class " + t.qos +
          ", this build's class is " + QosClassName(info->qos));
    play.insert(t.name);
  }
  for (const auto& n : options.topics) {
    bool recorded = false;
    for (const auto& t : bag.topics()) recorded |= t.name == n;
    if (!recorded)
      return Status::InvalidArgument("topics: '" + n + "' is not in the bag");
  }
  PlayWriters writers(&p);
  if (options.wait_readers > 0) {
    for (const auto& n : play) {
      RawWriter* w;
      GAMATR_RETURN_IF_ERROR(writers.Get(n, 0, &w));
      if (!w->WaitMatched(options.wait_readers, options.wait_timeout_s))
        return Status::Timeout("play: fewer than " +
                               std::to_string(options.wait_readers) +
                               " readers of " + n + " after " +
                               std::to_string(options.wait_timeout_s) + " s");
      writers.Drop(n, 0);  // the readers are known now: new writers match
    }
  }
  std::vector<double> errors;
  const std::vector<std::string> only(play.begin(), play.end());
  Status failed = Status::Ok();
  for (int loop = 0; loop < options.loops && failed.ok(); ++loop) {
    int64_t t0_rec = -1;
    std::chrono::steady_clock::time_point t0;
    BagReadStats rs;
    GAMATR_RETURN_IF_ERROR(bag.ForEach(
        only,
        [&](const BagMessage& m) {
          if (stop_now()) return false;
          if (!play.count(m.topic)) {
            ++stats->not_replayed;
            return true;
          }
          if (options.rate > 0) {
            if (t0_rec < 0) {
              t0_rec = m.recv_ns;
              t0 = std::chrono::steady_clock::now();
            }
            const auto due =
                t0 +
                std::chrono::nanoseconds(static_cast<int64_t>(
                    static_cast<double>(m.recv_ns - t0_rec) / options.rate));
            std::this_thread::sleep_until(due);
            errors.push_back(std::abs(static_cast<double>(
                (std::chrono::steady_clock::now() - due).count())));
          }
          TopicCounts& c = stats->published[m.topic];
          RawWriter* w = nullptr;
          if (m.state == InstanceState::kNoWriters) {
            writers.Drop(m.topic, m.writer);
            ++c.notifications;
            return true;
          }
          failed = writers.Get(m.topic, m.writer, &w);
          if (!failed.ok()) return false;
          if (m.state == InstanceState::kDisposed) {
            failed = w->Dispose(m.key);
            ++c.notifications;
          } else {
            failed = w->WriteWithHash(m.key, m.schema, m.version, m.hash,
                                      m.payload, 30.0);
            ++c.samples;
            c.bytes += static_cast<int64_t>(m.payload.size());
          }
          return failed.ok();
        },
        &rs));
    stats->read.rows += rs.rows;
    stats->read.bad_rows += rs.bad_rows;
    stats->read.missing += rs.missing;
    for (auto& pr : rs.problems) stats->read.problems.push_back(pr);
    if (stop_now()) break;
  }
  GAMATR_RETURN_IF_ERROR(failed);
  stats->timing_error_median_ns = Percentile(errors, 0.5);
  stats->timing_error_p99_ns = Percentile(errors, 0.99);
  return writers.Drain(options.drain_timeout_s);
}

}  // namespace gamatr::bus
