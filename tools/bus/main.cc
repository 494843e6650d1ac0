// gamatr-bus: the message bus from the command line.
//   echo TOPIC          print live samples of a gamatr topic as text
//   ping / pong         round-trip latency of 64 B and 64 KB payloads
//                       (--listener: answered in Cyclone's callbacks)
//   throughput          1 MB policy-weight messages, one writer and one
//                       reader process (the reader is started by the writer)
//   hello               publish heartbeats until killed (liveliness tests)
//   garble              garbled samples into the topics a run receives
//   record / info / play  bags: record topics, describe a bag, play it back
#include <google/protobuf/text_format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bag_cmd.h"
#include "bus/bus.h"
#include "bus/transport.h"
#include "common/cli.h"
#include "common/clock.h"
#include "common/instance.h"
#include "common/process.h"
#include "gamatr.pb.h"
#include "garble.h"

using gamatr::Status;
namespace bus = gamatr::bus;
namespace msg = gamatr::msg;

extern char** environ;

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

using gamatr::tool::Check;
using gamatr::tool::Failure;

struct CommonFlags {
  uint32_t domain = 0;
  std::string prefix = "gamatr";
  std::string config = "loopback";
  void Add(CLI::App* a) {
    // The same environment defaults as the services.
    if (const char* v = std::getenv("GAMATR_PREFIX")) prefix = v;
    if (const char* v = std::getenv("GAMATR_DDS_CONFIG")) config = v;
    if (const char* v = std::getenv("GAMATR_DDS_SECURITY")) secure = v;
    a->add_option("--domain", domain, "DDS domain id (env GAMATR_DOMAIN)")
        ->envname("GAMATR_DOMAIN")
        ->check(CLI::Range(0u, bus::kMaxDomainId));
    a->add_option("--prefix", prefix, "topic prefix of the run");
    a->add_option("--dds-config", config,
                  "Cyclone config: loopback, XML text, file://PATH, or '' for "
                  "CYCLONEDDS_URI");
    a->add_option("--secure", secure,
                  "DDS Security: credentials directory of this identity "
                  "(deploy/pki.sh; env GAMATR_DDS_SECURITY)");
  }
  std::string secure;
  bus::BusOptions Options() const {
    bus::BusOptions o;
    o.domain_id = domain;
    o.topic_prefix = prefix;
    o.config = config;
    o.security_dir = secure;
    return o;
  }
  bus::Participant Open() const {
    bus::Participant p;
    Check(bus::Participant::Open(Options(), &p));
    return p;
  }
  std::vector<std::string> Args() const {
    std::vector<std::string> a = {"--domain",     std::to_string(domain),
                                  "--prefix",     prefix,
                                  "--dds-config", config};
    if (!secure.empty()) {
      a.push_back("--secure");
      a.push_back(secure);
    }
    return a;
  }
};

std::string Abbrev(const google::protobuf::Message& m, size_t limit) {
  std::string s = m.ShortDebugString();
  if (s.size() > limit)
    s = s.substr(0, limit) + "... (" + std::to_string(s.size()) + " chars)";
  return s;
}

// Opens a transport of the flags' domain, prefix and config.
std::unique_ptr<bus::DdsTransport> OpenTransport(const CommonFlags& f) {
  const bus::BusOptions o = f.Options();
  std::unique_ptr<bus::DdsTransport> t;
  Check(bus::DdsTransport::Open(o, &t));
  return t;
}

const bus::TopicInfo& KnownTopic(const std::string& topic) {
  const bus::TopicInfo* info = bus::FindTopic(topic);
  if (!info) {
    std::string known;
    for (const auto& t : bus::AllTopics())
      known += (known.empty() ? "" : ", ") + std::string(t.name);
    throw Failure{2, "topic: unknown '" + topic + "' (known: " + known + ")"};
  }
  return *info;
}

// The topic table: name, QoS class and schema per line.
int RunTopics() {
  for (const auto& t : bus::AllTopics()) {
    std::printf("%s %s %s %s\n", t.name, bus::QosClassName(t.qos),
                t.schema().c_str(), t.learner_only ? "learner" : "any");
  }
  return 0;
}

// Samples of any topic, parsed with the schema of the topic table.
int RunEcho(const CommonFlags& f, const std::string& topic, int count,
            double timeout) {
  KnownTopic(topic);
  std::unique_ptr<bus::DdsTransport> t = OpenTransport(f);
  Check(t->Subscribe(topic));
  int seen = 0;
  const int64_t deadline = timeout > 0 ? gamatr::MonotonicNanos() +
                                             static_cast<int64_t>(timeout * 1e9)
                                       : -1;
  while (!g_stop && (count <= 0 || seen < count)) {
    if (deadline > 0 && gamatr::MonotonicNanos() > deadline) break;
    std::vector<bus::Incoming> got;
    Check(t->Receive(&got, 0.5));
    for (auto& s : got) {
      if (!s.valid) {
        std::printf("[%s] key=%s instance %s\n", topic.c_str(), s.key.c_str(),
                    s.state == bus::InstanceState::kDisposed
                        ? "disposed"
                        : "has no writers");
        continue;
      }
      std::printf("[%s] key=%s %s\n", topic.c_str(), s.key.c_str(),
                  Abbrev(*s.msg, 2000).c_str());
      ++seen;
    }
    std::fflush(stdout);
  }
  uint64_t rejected = 0;
  for (const auto& [name, rc] : t->Rejected()) rejected += rc.total();
  std::fprintf(stderr, "echo: %d samples, %llu rejected\n", seen,
               static_cast<unsigned long long>(rejected));
  return 0;
}

// One sample of any topic from protobuf text format.
int RunPublish(const CommonFlags& f, const std::string& topic,
               const std::string& text, const std::string& key,
               int wait_readers, double linger_s) {
  const bus::TopicInfo& info = KnownTopic(topic);
  std::unique_ptr<google::protobuf::Message> m(info.prototype->New());
  if (!google::protobuf::TextFormat::ParseFromString(text, m.get())) {
    throw Failure{2, "--text: not a " + info.schema() + " in text format"};
  }
  // Policy weights carry a checksum of their tensors: filled in unless the
  // text gives one.
  if (auto* w = dynamic_cast<msg::PolicyWeights*>(m.get());
      w && w->checksum() == 0) {
    w->set_checksum(bus::WeightsChecksum(*w));
  }
  std::unique_ptr<bus::DdsTransport> t = OpenTransport(f);
  Check(t->Advertise(topic));
  if (wait_readers > 0 && !t->WaitMatched(topic, wait_readers, 10.0))
    throw Failure{2, "publish: no reader of '" + topic + "' within 10 s"};
  Check(t->Publish(topic, key, *m, 10.0));
  std::printf("published: %s key=%s\n", topic.c_str(), key.c_str());
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration<double>(std::max(0.3, linger_s));
  while (!g_stop && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  return 0;
}

// ---- ping / pong ------------------------------------------------------------

// Listener mode (--listener) of ping and pong: each probe is answered, and
// each reply followed by the next probe, inside the reader's data-available
// callback on Cyclone's receive thread, as ddsperf does by default; the
// main thread only waits for the end. Without it, a thread waits on the
// reader's WaitSet and wakes for each sample.
struct ListenerWait {
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::string error;
  void Finish(std::string why = {}) {
    std::lock_guard<std::mutex> lock(mu);
    done = true;
    if (error.empty()) error = std::move(why);
    cv.notify_all();
  }
  // Until Finish, a signal, or `deadline_ns` (< 0: none); true if finished.
  bool Wait(int64_t deadline_ns) {
    std::unique_lock<std::mutex> lock(mu);
    while (!done && !g_stop &&
           (deadline_ns < 0 || gamatr::MonotonicNanos() < deadline_ns))
      cv.wait_for(lock, std::chrono::milliseconds(100));
    return done;
  }
};

int RunPongListener(bus::Reader<msg::Probe>& in, bus::Writer<msg::Probe>& out,
                    int64_t deadline) {
  ListenerWait wait;
  std::vector<bus::Sample<msg::Probe>> got;
  Check(in.SetOnData([&] {
    got.clear();
    Status s = in.Take(&got, 0);
    for (auto& x : got) {
      if (!s.ok()) break;
      if (!x.valid) continue;
      if (x.msg.sequence() == UINT64_MAX) return wait.Finish();
      s = out.Publish("pong", x.msg);
    }
    if (!s.ok()) wait.Finish(s.message());
  }));
  wait.Wait(deadline);
  if (!wait.error.empty()) throw Failure{1, "pong: " + wait.error};
  return 0;
}

int RunPong(const CommonFlags& f, double timeout, bool listener) {
  bus::Participant p = f.Open();
  bus::Reader<msg::Probe> in;
  bus::Writer<msg::Probe> out;
  Check(in.Open(p, bus::kPingTopic));
  Check(out.Open(p, bus::kPongTopic));
  const int64_t deadline = timeout > 0 ? gamatr::MonotonicNanos() +
                                             static_cast<int64_t>(timeout * 1e9)
                                       : -1;
  if (listener) return RunPongListener(in, out, deadline);
  std::vector<bus::Sample<msg::Probe>> got;
  while (!g_stop && (deadline < 0 || gamatr::MonotonicNanos() < deadline)) {
    got.clear();
    Check(in.Take(&got, 0.5));
    for (auto& s : got) {
      if (!s.valid) continue;
      if (s.msg.sequence() == UINT64_MAX) return 0;  // the pinger is done
      Check(out.Publish("pong", s.msg));
    }
  }
  return 0;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  size_t i = static_cast<size_t>(q * (v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// A probe without its reply is sent again after kResendNs; the run ends
// after kNoReplyNs without one.
constexpr int64_t kResendNs = 500'000'000;
constexpr int64_t kNoReplyNs = 5'000'000'000;

// Ping in listener mode: the reply's callback records the round trip and
// sends the next probe. Thread safety: Run is called from one thread; the
// callback runs on Cyclone's receive thread; mu_ guards the round's state.
class ListenerPinger {
 public:
  ListenerPinger(bus::Reader<msg::Probe>* in, bus::Writer<msg::Probe>* out)
      : in_(in), out_(out) {}
  Status Start() {
    return in_->SetOnData([this] { OnReply(); });
  }
  // warmup + count round trips of `probe` (its sequence numbers go on from
  // *seq); the round trips after the warm-up, in us.
  std::vector<double> Run(msg::Probe* probe, uint64_t* seq, int count,
                          int warmup) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      probe_ = probe;
      seq_ = seq;
      total_ = warmup + count;
      warmup_ = warmup;
      sent_ = 0;
      rtts_.clear();
      {
        std::lock_guard<std::mutex> w(wait_.mu);
        wait_.done = false;
      }
      Status s = SendLocked();  // the callback sends the rest
      if (!s.ok()) throw Failure{1, "ping: " + s.message()};
    }
    // A probe without a reply for 0.5 s is sent again (the pong's reader
    // may not have matched this writer yet when it went out: a volatile
    // sample is then lost); none for 5 s ends the run.
    int last = -1;
    int64_t progress_ns = gamatr::MonotonicNanos();
    while (!wait_.Wait(gamatr::MonotonicNanos() + kResendNs)) {
      if (g_stop) break;
      std::lock_guard<std::mutex> lock(mu_);
      const int64_t now = gamatr::MonotonicNanos();
      if (sent_ != last) {
        last = sent_;
        progress_ns = now;
        continue;
      }
      if (now - progress_ns > kNoReplyNs)
        throw Failure{2, "ping: no reply within 5 s"};
      Status s = ResendLocked();
      if (!s.ok()) throw Failure{1, "ping: " + s.message()};
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (!wait_.error.empty()) throw Failure{1, "ping: " + wait_.error};
    total_ = 0;  // late callbacks send nothing
    return rtts_;
  }

 private:
  Status SendLocked() {
    probe_->set_sequence(++*seq_);
    ++sent_;
    return ResendLocked();
  }
  // The probe in flight (again), its round trip timed from now.
  Status ResendLocked() {
    t0_ = gamatr::MonotonicNanos();
    probe_->set_send_time_ns(t0_);
    return out_->Publish("ping", *probe_);
  }
  void OnReply() {
    std::lock_guard<std::mutex> lock(mu_);
    got_.clear();
    Status s = in_->Take(&got_, 0);
    if (total_ == 0 || seq_ == nullptr) return;
    bool back = false;
    for (auto& x : got_) back |= x.valid && x.msg.sequence() == *seq_;
    if (s.ok() && back) {
      const int64_t now = gamatr::MonotonicNanos();
      if (sent_ > warmup_) rtts_.push_back((now - t0_) / 1e3);
      if (sent_ >= total_ || g_stop) return wait_.Finish();
      s = SendLocked();
    }
    if (!s.ok()) wait_.Finish(s.message());
  }

  bus::Reader<msg::Probe>* in_;
  bus::Writer<msg::Probe>* out_;
  std::mutex mu_;
  msg::Probe* probe_ = nullptr;
  uint64_t* seq_ = nullptr;
  int total_ = 0, warmup_ = 0, sent_ = 0;
  int64_t t0_ = 0;
  std::vector<double> rtts_;
  std::vector<bus::Sample<msg::Probe>> got_;
  ListenerWait wait_;
};

int RunPing(const CommonFlags& f, const std::vector<int>& sizes, int count,
            int warmup, bool listener) {
  bus::Participant p = f.Open();
  bus::Writer<msg::Probe> out;
  bus::Reader<msg::Probe> in;
  Check(out.Open(p, bus::kPingTopic));
  Check(in.Open(p, bus::kPongTopic));
  if (!out.WaitMatched(1, 20.0) || in.Matched() < 1) {
    // The pong's writer may match a little after its reader.
    for (int i = 0; i < 200 && in.Matched() < 1; ++i) {
      std::vector<bus::Sample<msg::Probe>> none;
      Check(in.Take(&none, 0.05));
    }
    if (out.Matched() < 1 || in.Matched() < 1)
      throw Failure{2, "ping: no pong process found on this domain/prefix"};
  }
  std::unique_ptr<ListenerPinger> pinger;
  if (listener) {
    pinger = std::make_unique<ListenerPinger>(&in, &out);
    Check(pinger->Start());
  }
  uint64_t seq = 0;
  for (int size : sizes) {
    msg::Probe probe;
    probe.set_sequence(UINT64_MAX / 2);
    probe.set_send_time_ns(INT64_MAX / 2);
    // Pad the payload so the serialised probe is `size` bytes.
    for (int pad = std::max(0, size); pad >= 0; --pad) {
      probe.set_payload(std::string(pad, 'x'));
      if (static_cast<int>(probe.ByteSizeLong()) <= size) break;
    }
    std::vector<double> rtts;
    if (pinger) rtts = pinger->Run(&probe, &seq, count, warmup);
    for (int i = 0; !listener && i < warmup + count && !g_stop; ++i) {
      probe.set_sequence(++seq);
      int64_t t0 = gamatr::MonotonicNanos();
      probe.set_send_time_ns(t0);
      Check(out.Publish("ping", probe));
      // Sent again after 0.5 s without its reply (as in listener mode);
      // none for 5 s ends the run.
      bool back = false;
      const int64_t first = t0;
      while (!back) {
        const int64_t left = t0 + kResendNs - gamatr::MonotonicNanos();
        if (left <= 0) {
          t0 = gamatr::MonotonicNanos();
          if (t0 - first > kNoReplyNs)
            throw Failure{2, "ping: no reply within 5 s"};
          probe.set_send_time_ns(t0);
          Check(out.Publish("ping", probe));
          continue;
        }
        std::vector<bus::Sample<msg::Probe>> got;
        Check(in.Take(&got, left / 1e9));
        for (auto& s : got) back |= s.valid && s.msg.sequence() == seq;
      }
      if (i >= warmup) rtts.push_back((gamatr::MonotonicNanos() - t0) / 1e3);
    }
    std::printf("payload_bytes: %zu\n", probe.ByteSizeLong());
    std::printf("samples: %zu\n", rtts.size());
    std::printf("rtt_median_us: %.1f\n", Percentile(rtts, 0.5));
    std::printf("rtt_p99_us: %.1f\n", Percentile(rtts, 0.99));
    std::fflush(stdout);
  }
  msg::Probe done;
  done.set_sequence(UINT64_MAX);
  Check(out.Publish("ping", done));
  return 0;
}

// ---- throughput
// ---------------------------------------------------------------

msg::PolicyWeights MakeWeights(size_t bytes, int64_t version) {
  msg::PolicyWeights w;
  w.set_run("throughput");
  w.set_version(version);
  auto* t = w.add_tensors();
  t->set_name("blob");
  const int64_t n = static_cast<int64_t>(bytes / sizeof(float));
  t->add_shape(n);
  t->mutable_data()->Resize(static_cast<int>(n), 0.0f);
  for (int64_t i = 0; i < n; ++i)
    t->set_data(static_cast<int>(i),
                static_cast<float>((i * 7 + version) % 1000));
  w.set_checksum(bus::WeightsChecksum(w));
  return w;
}

int RunThroughputReader(const CommonFlags& f, int count) {
  bus::Participant p = f.Open();
  bus::Reader<msg::PolicyWeights> in;
  bus::Writer<msg::Probe> report;
  Check(in.Open(p, bus::kBulkTopic));
  Check(report.Open(p, bus::kPongTopic));
  int got_n = 0;
  uint64_t bytes = 0;
  int64_t first = 0, last = 0;
  const int64_t deadline =
      gamatr::MonotonicNanos() + static_cast<int64_t>(120e9);
  while (got_n < count && gamatr::MonotonicNanos() < deadline && !g_stop) {
    std::vector<bus::Sample<msg::PolicyWeights>> got;
    Check(in.Take(&got, 1.0));
    for (auto& s : got) {
      if (!s.valid) continue;
      if (got_n == 0) first = gamatr::MonotonicNanos();
      ++got_n;
      bytes += s.msg.ByteSizeLong();
      last = gamatr::MonotonicNanos();
    }
  }
  msg::Probe r;
  r.set_sequence(static_cast<uint64_t>(got_n));
  r.set_send_time_ns(last - first);
  r.set_payload(std::to_string(bytes) + " " +
                std::to_string(in.rejected().total()));
  report.WaitMatched(1, 10.0);
  Check(report.Publish("report", r));
  std::this_thread::sleep_for(
      std::chrono::milliseconds(500));  // let it flush before exit
  return 0;
}

int RunThroughput(const CommonFlags& f, const std::string& self, int count,
                  size_t bytes) {
  std::vector<std::string> args = {self, "throughput", "--reader", "--count",
                                   std::to_string(count)};
  for (auto& a : f.Args()) args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t child;
  if (posix_spawn(&child, self.c_str(), nullptr, nullptr, argv.data(),
                  environ) != 0) {
    throw Failure{2, "throughput: cannot start the reader process"};
  }
  bus::Participant p = f.Open();
  bus::Writer<msg::PolicyWeights> out;
  bus::Reader<msg::Probe> report;
  Check(out.Open(p, bus::kBulkTopic));
  Check(report.Open(p, bus::kPongTopic));
  if (!out.WaitMatched(1, 30.0))
    throw Failure{2, "throughput: reader process did not appear"};
  std::vector<msg::PolicyWeights> msgs;
  for (int v = 0; v < 4; ++v) msgs.push_back(MakeWeights(bytes, v));
  int64_t t0 = gamatr::MonotonicNanos();
  for (int i = 0; i < count; ++i) Check(out.Publish("w", msgs[i % 4], 60.0));
  int64_t t_written = gamatr::MonotonicNanos();
  std::vector<bus::Sample<msg::Probe>> got;
  while (got.empty()) {
    Check(report.Take(&got, 60.0));
    if (got.empty()) throw Failure{2, "throughput: no report from the reader"};
  }
  int status = 0;
  waitpid(child, &status, 0);
  const msg::Probe& r = got.front().msg;
  unsigned long long rbytes = 0, rejected = 0;
  std::sscanf(r.payload().c_str(), "%llu %llu", &rbytes, &rejected);
  double reader_s = r.send_time_ns() / 1e9;
  double writer_s = (t_written - t0) / 1e9;
  std::printf("messages: %llu of %d received, %llu rejected\n",
              static_cast<unsigned long long>(r.sequence()), count, rejected);
  std::printf("message_bytes: %zu\n", msgs[0].ByteSizeLong());
  std::printf("writer_seconds: %.3f\n", writer_s);
  // Rate over the reader's span from first to last sample, and n-1 gaps.
  double n = static_cast<double>(r.sequence());
  double msgs_per_s = reader_s > 0 ? (n - 1) / reader_s : 0;
  std::printf("messages_per_s: %.1f\n", msgs_per_s);
  std::printf("MB_per_s: %.1f\n", msgs_per_s * msgs[0].ByteSizeLong() / 1e6);
  return r.sequence() == static_cast<uint64_t>(count) ? 0 : 1;
}

// ---- hello
// --------------------------------------------------------------------

int RunHello(const CommonFlags& f, const std::string& role, double lease) {
  bus::BusOptions o = f.Options();
  o.qos.liveliness_lease_s = lease;
  bus::Participant p;
  Check(bus::Participant::Open(o, &p));
  bus::Writer<msg::Hello> w;
  Check(w.Open(p, bus::kHelloTopic));
  msg::Hello h;
  h.set_role(role);
  h.set_instance(gamatr::MakeInstanceId(role));
  h.set_pid(::getpid());
  h.set_host(gamatr::HostName());
  std::printf("hello: instance %s\n", h.instance().c_str());
  std::fflush(stdout);
  while (!g_stop) {
    h.set_sequence(h.sequence() + 1);
    Check(w.Publish(h.instance(), h));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  return 0;
}

// ---- publish-metric ---------------------------------------------------------

int RunPublishMetric(const CommonFlags& f, const std::string& source,
                     const std::string& name,
                     const std::vector<std::string>& labels, int64_t step,
                     int count, double value, double linger_s) {
  bus::Participant p = f.Open();
  bus::Writer<msg::Metric> w;
  Check(w.Open(p, bus::kMetricsTopic));
  w.WaitMatched(1, 5.0);
  for (int i = 0; i < count; ++i) {
    msg::Metric m;
    m.set_source(source);
    m.set_name(name);
    m.set_step(step + i);
    m.set_wall_time(std::chrono::duration<double>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count());
    m.set_value(value + i);
    std::string key = source + "/" + name;
    for (const auto& kv : labels) {
      auto eq = kv.find('=');
      if (eq == std::string::npos)
        throw Failure{2, "--label " + kv + ": expected KEY=VALUE"};
      (*m.mutable_labels())[kv.substr(0, eq)] = kv.substr(eq + 1);
      key += "/" + kv.substr(eq + 1);
    }
    Check(w.Publish(key + "/" + std::to_string(step + i), m));
  }
  // Reliable delivery to matched readers before the process exits; with
  // --linger the writer stays to serve its history to late joiners.
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration<double>(std::max(0.3, linger_s));
  while (!g_stop && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return 0;
}

// ---- garble -----------------------------------------------------------------

// `count` garbled samples into each topic, in bursts of `burst` (unique
// keys; after each burst the matched readers' acknowledgements are awaited
// and the burst's instances disposed, so no reader history overwrites one
// before it is taken). Prints per topic the count each receiver must have
// rejected, by reason.
int RunGarble(const CommonFlags& f, const std::vector<std::string>& topics,
              int64_t count, int burst, uint64_t seed, double settle_s) {
  if (count < 0) throw Failure{2, "--count: must be >= 0"};
  if (burst < 1) throw Failure{2, "--burst: must be >= 1"};
  bus::Participant p = f.Open();
  int failures = 0;
  for (const std::string& topic : topics) {
    std::unique_ptr<gamatr::tool::Garbler> g;
    Status s = gamatr::tool::Garbler::Create(topic, seed, &g);
    if (!s.ok()) throw Failure{2, "--topics: " + s.message()};
    bus::RawWriter w;
    Check(w.Open(p, topic));
    // Every receiver matched: at least one, and no new one for settle_s.
    if (!w.WaitMatched(1, 30))
      throw Failure{1, topic + ": no reader matched in 30 s"};
    for (int last = -1; last != w.Matched();) {
      last = w.Matched();
      std::this_thread::sleep_for(std::chrono::duration<double>(settle_s));
    }
    const int readers = w.Matched();
    std::map<bus::Reject, int64_t> expect;
    const double t0 = gamatr::MonotonicSeconds();
    std::vector<std::string> keys;
    for (int64_t i = 0; i < count && !g_stop; ++i) {
      const gamatr::tool::GarbledSample x = g->Make(static_cast<uint64_t>(i));
      ++expect[x.expect];
      keys.push_back("garble/" + topic + "/" + std::to_string(i));
      Check(w.WriteWithHash(keys.back(), x.schema, x.version, x.hash, x.payload,
                            30));
      if (static_cast<int>(keys.size()) == burst || i + 1 == count) {
        Check(w.WaitForAcks(60));
        for (const auto& k : keys) Check(w.Dispose(k));
        keys.clear();
      }
    }
    Check(w.WaitForAcks(60));
    const double secs = gamatr::MonotonicSeconds() - t0;
    std::printf("garble: %s: %lld samples to %d reader(s) in %.1f s;",
                topic.c_str(), static_cast<long long>(count), readers, secs);
    for (const bus::RejectReason& r : bus::RejectReasons())
      std::printf(" %s %lld", r.label,
                  static_cast<long long>(expect[r.reason]));
    std::printf(" accepted %lld\n",
                static_cast<long long>(expect[bus::Reject::kNone]));
    std::fflush(stdout);
    failures += expect[bus::Reject::kNone] > 0;
  }
  // The writers stay until the disposals are acknowledged, then go.
  return failures == 0 ? 0 : 1;
}

// A subcommand: its flags, registered on the app, and how it runs (its
// flag values live in the closure).
struct Command {
  CLI::App* app;
  std::function<int()> run;
};

Command AddGarble(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::vector<std::string> topics = {
        bus::kPairingTopic, bus::kTrajectoryTopic, bus::kWeightsTopic,
        bus::kControlTopic, bus::kMetricsTopic,    bus::kHelloTopic,
        bus::kTraceTopic};
    int64_t count = 600;
    int burst = 1000;
    uint64_t seed = 1;
    double settle = 1.0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand(
      "garble",
      "garbled samples (truncated, bit-flipped, wrong schema or "
      "version, inconsistent, huge declared size) into topics");
  c->add_option("--topics", f->topics, "topics (default: all a run receives)")
      ->delimiter(',');
  c->add_option("--count", f->count, "samples per topic (600)");
  c->add_option("--burst", f->burst,
                "samples between acknowledgement waits (1000)");
  c->add_option("--seed", f->seed, "seed of the garbling (1)");
  c->add_option("--settle", f->settle,
                "seconds with no new reader before writing (1)");
  common.Add(c);
  return {c, [f, &common] {
            return RunGarble(common, f->topics, f->count, f->burst, f->seed,
                             f->settle);
          }};
}

Command AddEcho(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::string topic;
    int count = 0;
    double timeout = 0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand("echo", "print live samples of a topic");
  c->add_option("topic", f->topic,
                "pairing, trajectory, weights, control, metrics, hello, ...")
      ->required();
  c->add_option("--count", f->count, "stop after N samples");
  c->add_option("--timeout", f->timeout, "stop after S seconds");
  common.Add(c);
  return {c, [f, &common] {
            return RunEcho(common, f->topic, f->count, f->timeout);
          }};
}

Command AddTopics(CLI::App& app) {
  CLI::App* c = app.add_subcommand(
      "topics",
      "list the topics: name, QoS class, schema, writers (learner or any)");
  return {c, [] { return RunTopics(); }};
}

Command AddPublish(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::string topic, text, key = "bus-tool";
    int readers = 0;
    double linger = 0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c =
      app.add_subcommand("publish", "publish one sample of any topic");
  c->add_option("topic", f->topic, "a topic of the table")->required();
  c->add_option("--text", f->text,
                "the message in protobuf text format (default: empty)");
  c->add_option("--key", f->key, "instance key");
  c->add_option("--wait-readers", f->readers,
                "wait (up to 10 s) until this many readers match");
  c->add_option("--linger", f->linger,
                "stay S seconds to serve late subscribers");
  common.Add(c);
  return {c, [f, &common] {
            return RunPublish(common, f->topic, f->text, f->key, f->readers,
                              f->linger);
          }};
}

Command AddPong(CLI::App& app, CommonFlags& common) {
  auto timeout = std::make_shared<double>(0);
  auto listener = std::make_shared<bool>(false);
  CLI::App* c = app.add_subcommand("pong", "echo ping probes back");
  c->add_option("--timeout", *timeout, "exit after S seconds");
  c->add_flag("--listener", *listener,
              "answer in the reader's data-available callback (Cyclone's "
              "receive thread) instead of a thread waiting on a WaitSet");
  common.Add(c);
  return {c, [timeout, listener, &common] {
            return RunPong(common, *timeout, *listener);
          }};
}

Command AddPing(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::vector<int> sizes = {64, 65536};
    int count = 2000, warmup = 100;
    bool listener = false;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c =
      app.add_subcommand("ping", "round-trip latency against a pong process");
  c->add_option("--sizes", f->sizes, "payload sizes in bytes");
  c->add_option("--count", f->count, "round trips per size");
  c->add_option("--warmup", f->warmup, "round trips discarded first");
  c->add_flag("--listener", f->listener,
              "send each probe from the reply's data-available callback "
              "(Cyclone's receive thread), as ddsperf's default mode");
  common.Add(c);
  return {c, [f, &common] {
            return RunPing(common, f->sizes, f->count, f->warmup, f->listener);
          }};
}

Command AddThroughput(CLI::App& app, CommonFlags& common) {
  struct Flags {
    int count = 500;
    size_t bytes = 1 << 20;
    bool reader = false;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand(
      "throughput", "1 MB policy weights, writer -> reader process");
  c->add_option("--count", f->count, "messages");
  c->add_option("--bytes", f->bytes, "tensor bytes per message");
  c->add_flag("--reader", f->reader, "(internal) act as the reader process");
  common.Add(c);
  return {c, [f, &common] {
            if (f->reader) return RunThroughputReader(common, f->count);
            return RunThroughput(common, "/proc/self/exe", f->count, f->bytes);
          }};
}

Command AddHello(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::string role = "bus-tool";
    double lease = 2.0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand("hello", "publish heartbeats until killed");
  c->add_option("--role", f->role, "role name");
  c->add_option("--lease", f->lease, "liveliness lease in seconds");
  common.Add(c);
  return {c, [f, &common] { return RunHello(common, f->role, f->lease); }};
}

Command AddPublishMetric(CLI::App& app, CommonFlags& common) {
  struct Flags {
    std::string source = "test", name;
    std::vector<std::string> labels;
    int64_t step = 0;
    int count = 1;
    double value = 0, linger = 0;
  };
  auto f = std::make_shared<Flags>();
  CLI::App* c = app.add_subcommand("publish-metric",
                                   "publish metric samples (tests, scripts)");
  c->add_option("--source", f->source, "source");
  c->add_option("--name", f->name, "metric name")->required();
  c->add_option("--label", f->labels, "KEY=VALUE label");
  c->add_option("--step", f->step, "first step");
  c->add_option("--count", f->count,
                "samples (steps step .. step + count - 1, value + i)");
  c->add_option("--value", f->value, "value of the first sample");
  c->add_option("--linger", f->linger,
                "stay S seconds to serve late subscribers");
  common.Add(c);
  return {c, [f, &common] {
            return RunPublishMetric(common, f->source, f->name, f->labels,
                                    f->step, f->count, f->value, f->linger);
          }};
}

Command AddRecord(CLI::App& app, CommonFlags& common) {
  auto f = std::make_shared<gamatr::tool::RecordFlags>();
  CLI::App* c = app.add_subcommand(
      "record", "record topics into a bag (SQLite) until Ctrl-C");
  c->add_option("--out", f->out, "the bag to create (must not exist)")
      ->required();
  c->add_option("--topics", f->topics, "topics to record")->delimiter(',');
  c->add_flag("--all", f->all, "record every topic of the table");
  c->add_flag("--split", f->split,
              "the bag is a directory of parts of at most --max-size MB");
  c->add_option("--max-size", f->max_size_mb,
                "MB per part with --split (default 1024)");
  c->add_option("--compress", f->compress, "payloads: none or zstd");
  c->add_option("--zstd-level", f->zstd_level, "zstd level 1..19 (1)");
  c->add_option("--duration", f->duration_s, "stop after S seconds");
  c->add_flag("--quiet", f->quiet, "no start line");
  common.Add(c);
  return {c, [f, &common] {
            return gamatr::tool::RunRecord(common.Options(), *f, &g_stop);
          }};
}

Command AddInfo(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("info", "what a bag holds");
  c->add_option("bag", *path, "a bag file or directory")->required();
  return {c, [path] { return gamatr::tool::RunInfo(*path); }};
}

Command AddPlay(CLI::App& app, CommonFlags& common) {
  auto f = std::make_shared<gamatr::tool::PlayFlags>();
  CLI::App* c = app.add_subcommand(
      "play", "republish a bag at its recorded timing (or --rate)");
  c->add_option("bag", f->bag, "a bag file or directory")->required();
  c->add_option("--rate", f->rate,
                "speed: recorded gaps / R; 0 as fast as possible (1)");
  c->add_option("--topics", f->topics, "topics to play (default: all)")
      ->delimiter(',');
  c->add_flag("--loop", f->loop, "play again and again until Ctrl-C");
  c->add_option("--loops", f->loops, "play N times (1)");
  c->add_flag("--start-paused", f->start_paused,
              "wait for Enter on stdin before the first message");
  c->add_option("--wait-readers", f->wait_readers,
                "first wait (up to 10 s) for N readers of each topic");
  c->add_option("--linger", f->linger_s,
                "stay S seconds after the last message (late joiners)");
  common.Add(c);
  return {c, [f, &common] {
            return gamatr::tool::RunPlay(common.Options(), *f, &g_stop);
          }};
}

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  CLI::App app{"gamatr-bus: the gamatr message bus"};
  app.require_subcommand(1);
  CommonFlags common;
  const std::vector<Command> commands = {AddGarble(app, common),
                                         AddEcho(app, common),
                                         AddTopics(app),
                                         AddPublish(app, common),
                                         AddPong(app, common),
                                         AddPing(app, common),
                                         AddThroughput(app, common),
                                         AddHello(app, common),
                                         AddPublishMetric(app, common),
                                         AddRecord(app, common),
                                         AddInfo(app),
                                         AddPlay(app, common)};
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const Failure& f) {
    std::fprintf(stderr, "gamatr-bus: error: %s\n", f.msg.c_str());
    return f.code;
  }
  return 0;
}
