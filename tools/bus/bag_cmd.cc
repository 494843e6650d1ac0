#include "bag_cmd.h"

#include <algorithm>
#include <cinttypes>
#include <climits>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include "bus/bag.h"
#include "bus/bag_io.h"
#include "bus/metrics.h"
#include "common/clock.h"
#include "common/instance.h"
#include "common/process.h"
#include "gamatr.pb.h"

namespace gamatr::tool {
namespace fs = std::filesystem;

namespace {

std::string Utc(int64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1000000000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char b[64];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[80];
  std::snprintf(out, sizeof out, "%s.%03dZ", b,
                static_cast<int>((ns / 1000000) % 1000));
  return out;
}

std::string Mb(double bytes) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f MB", bytes / 1e6);
  return b;
}

int64_t BagFileBytes(const bus::BagReader& r) {
  int64_t n = 0;
  std::error_code ec;
  for (const auto& f : r.files()) {
    for (const char* suffix : {"", "-wal"}) {
      const auto s = fs::file_size(f + suffix, ec);
      if (!ec) n += static_cast<int64_t>(s);
    }
  }
  return n;
}

void PrintReadProblems(const bus::BagReadStats& st) {
  if (st.bad_rows || st.missing)
    std::printf("bad rows: %" PRId64 " (skipped), missing rows: %" PRId64 "\n",
                st.bad_rows, st.missing);
  for (const auto& p : st.problems) std::printf("damage: %s\n", p.c_str());
}

}  // namespace

int RunRecord(const bus::BusOptions& bus_options, const RecordFlags& f,
              volatile std::sig_atomic_t* stop) {
  if (f.out.empty()) throw Failure{2, "--out: required"};
  if (f.all == !f.topics.empty())
    throw Failure{2, "--topics / --all: give exactly one"};
  for (const auto& t : f.topics)
    if (!bus::FindTopic(t))
      throw Failure{2, "--topics: unknown topic '" + t +
                           "' (gamatr-bus topics lists them)"};
  bus::RecordOptions ro;
  ro.topics = f.topics;
  if (f.compress == "zstd") {
    ro.bag.zstd_level = f.zstd_level;
  } else if (f.compress != "none") {
    throw Failure{2, "--compress: '" + f.compress + "' (zstd or none)"};
  }
  if (f.max_size_mb != 0 && !f.split)
    throw Failure{2,
                  "--max-size: needs --split (the bag becomes a directory "
                  "of parts)"};
  if (f.split) {
    ro.bag.max_bytes = static_cast<int64_t>(
        (f.max_size_mb > 0 ? f.max_size_mb : 1024.0) * 1e6);
  }
  Check(ro.bag.Validate().WithContext("--max-size / --zstd-level"));
  // Its readers carry a recorder's endpoint name: a run started with
  // recorders to wait for (gamatr-learner --recorders) waits for them.
  bus::BusOptions named = bus_options;
  named.endpoint_name =
      std::string(bus::kRecorderEndpointPrefix) + MakeInstanceId("record");
  bus::Participant p;
  Check(bus::Participant::Open(named, &p));
  std::unique_ptr<bus::BagRecorder> rec;
  Check(bus::BagRecorder::Start(p, f.out, ro, &rec));
  if (!f.quiet)
    std::fprintf(stderr, "record: %s (domain %u, prefix %s); Ctrl-C stops\n",
                 f.out.c_str(), bus_options.domain_id,
                 bus_options.topic_prefix.c_str());
  const int64_t deadline =
      f.duration_s > 0
          ? MonotonicNanos() + static_cast<int64_t>(f.duration_s * 1e9)
          : INT64_MAX;
  while (!*stop && MonotonicNanos() < deadline) Check(rec->Poll(0.1), 1);
  Check(rec->Close(), 1);
  int64_t total = 0;
  for (const auto& [topic, c] : rec->counts()) {
    std::printf("recorded: %s samples=%" PRId64 " notifications=%" PRId64
                " bytes=%" PRId64 "\n",
                topic.c_str(), c.samples, c.notifications, c.bytes);
    total += c.samples + c.notifications;
  }
  const bus::BagWriter& bag = rec->bag();
  std::printf("recorded: %" PRId64 " rows, payload %" PRId64
              " B, stored %" PRId64 " B, %d file(s)\n",
              total, bag.payload_bytes(), bag.stored_bytes(), bag.parts());
  return 0;
}

int RunInfo(const std::string& path) {
  std::unique_ptr<bus::BagReader> r;
  Check(bus::BagReader::Open(path, &r));
  const auto& meta = r->metadata();
  auto get = [&](const char* k) {
    auto it = meta.find(k);
    return it == meta.end() ? std::string("?") : it->second;
  };
  struct PerTopic {
    int64_t samples = 0, notifications = 0, bytes = 0, stored = 0;
    std::set<uint64_t> writers;
    std::set<std::string> schemas;
  };
  std::map<std::string, PerTopic> per;
  int64_t first = INT64_MAX, last = INT64_MIN;
  msg::RunConfig run_config;
  bool have_config = false;
  int64_t first_iter = -1, last_iter = -1;
  std::string algo;
  bus::BagReadStats st;
  Check(r->ForEach(
      {},
      [&](const bus::BagMessage& m) {
        first = std::min(first, m.recv_ns);
        last = std::max(last, m.recv_ns);
        PerTopic& t = per[m.topic];
        t.writers.insert(m.writer);
        if (m.state != bus::InstanceState::kAlive) {
          ++t.notifications;
          return true;
        }
        ++t.samples;
        t.bytes += static_cast<int64_t>(m.payload.size());
        t.stored += m.stored_bytes;
        t.schemas.insert(m.schema);
        if (m.topic == bus::kControlTopic &&
            m.schema == msg::Control::descriptor()->full_name()) {
          msg::Control c;
          if (c.ParseFromString(m.payload)) {
            if (c.kind() == msg::Control::ASSIGN && c.has_run_config()) {
              run_config = c.run_config();
              have_config = true;
            }
            if (c.kind() == msg::Control::START_ITERATION) {
              if (first_iter < 0) first_iter = c.iteration();
              last_iter = std::max(last_iter, c.iteration());
            }
          }
        } else if (algo.empty() && m.topic == bus::kMetricsTopic &&
                   m.schema == msg::Metric::descriptor()->full_name()) {
          msg::Metric x;
          if (x.ParseFromString(m.payload) &&
              x.source() == bus::metrics::kLearner) {
            auto it = x.labels().find(bus::metrics::label::kAlgo);
            if (it != x.labels().end()) algo = it->second;
          }
        }
        return true;
      },
      &st));
  std::printf("bag: %s (%zu file(s), %s on disk, %s)\n", path.c_str(),
              r->files().size(),
              Mb(static_cast<double>(BagFileBytes(*r))).c_str(),
              get("clean") == "1" ? "closed cleanly"
                                  : "not closed: the recorder was stopped "
                                    "without closing it");
  std::printf("format: %s %s, compression %s\n", get("format").c_str(),
              get("format_version").c_str(), get("compression").c_str());
  std::printf("recorded: domain %s, prefix %s, host %s\n",
              get("domain").c_str(), get("prefix").c_str(),
              get("host").c_str());
  int64_t rows = 0, bytes = 0;
  for (const auto& [n, t] : per) {
    rows += t.samples + t.notifications;
    bytes += t.bytes;
  }
  if (rows > 0) {
    std::printf("duration: %.3f s, first %s, last %s\n",
                static_cast<double>(last - first) / 1e9, Utc(first).c_str(),
                Utc(last).c_str());
  } else {
    std::printf("duration: 0 s (no messages)\n");
  }
  int64_t stored = 0;
  for (const auto& [n, t] : per) stored += t.stored;
  std::printf("messages: %" PRId64 ", payload %s, stored %s\n", rows,
              Mb(static_cast<double>(bytes)).c_str(),
              Mb(static_cast<double>(stored)).c_str());
  std::printf("%-12s %-10s %-28s %10s %8s %12s %12s %7s\n", "topic", "qos",
              "schema", "samples", "notices", "bytes", "stored", "writers");
  for (const auto& t : r->topics()) {
    const PerTopic& c = per[t.name];
    std::printf("%-12s %-10s %-28s %10" PRId64 " %8" PRId64 " %12" PRId64
                " %12" PRId64 " %7zu\n",
                t.name.c_str(), t.qos.c_str(), t.schema.c_str(), c.samples,
                c.notifications, c.bytes, c.stored, c.writers.size());
    for (const auto& s : c.schemas)
      if (s != t.schema)
        std::printf("  (also samples of schema '%s': rejected on receipt)\n",
                    s.c_str());
  }
  if (have_config) {
    std::printf("run: %s, scenario %s, algorithm %s, seed %" PRIu64 "\n",
                run_config.run().c_str(), run_config.scenario().c_str(),
                algo.empty() ? "?" : algo.c_str(), run_config.seed());
  } else {
    std::printf("run: no run control recorded\n");
  }
  if (first_iter >= 0)
    std::printf("iterations: %" PRId64 "..%" PRId64 "\n", first_iter,
                last_iter);
  PrintReadProblems(st);
  return 0;
}

int RunPlay(const bus::BusOptions& bus_options, const PlayFlags& f,
            volatile std::sig_atomic_t* stop) {
  std::unique_ptr<bus::BagReader> r;
  Check(bus::BagReader::Open(f.bag, &r));
  bus::PlayOptions po;
  po.rate = f.rate;
  po.topics = f.topics;
  po.loops = f.loop ? INT_MAX : f.loops;
  po.wait_readers = f.wait_readers;
  Check(po.Validate().WithContext("--rate / --loops / --wait-readers"));
  bus::Participant p;
  Check(bus::Participant::Open(bus_options, &p));
  if (f.start_paused) {
    std::fprintf(stderr, "play: paused; press Enter to start\n");
    std::string line;
    std::getline(std::cin, line);
  }
  bus::PlayStats ps;
  const Status played = bus::PlayBag(
      p, *r, po, [stop] { return *stop != 0; }, &ps);
  // Topics the bag lacks are the caller's input; a bus failure is not.
  Check(played, played.code() == Status::Code::kInvalidArgument ? 2 : 1);
  for (const auto& [topic, c] : ps.published)
    std::printf("played: %s samples=%" PRId64 " notifications=%" PRId64
                " bytes=%" PRId64 "\n",
                topic.c_str(), c.samples, c.notifications, c.bytes);
  if (po.rate > 0)
    std::printf("timing: |error| median %.1f us, p99 %.1f us\n",
                ps.timing_error_median_ns / 1e3, ps.timing_error_p99_ns / 1e3);
  if (ps.not_replayed)
    std::printf("not played: %" PRId64 " rows of topics this build lacks\n",
                ps.not_replayed);
  PrintReadProblems(ps.read);
  const int64_t until =
      MonotonicNanos() + static_cast<int64_t>(f.linger_s * 1e9);
  while (!*stop && MonotonicNanos() < until) {
    struct timespec ts = {0, 50000000};
    nanosleep(&ts, nullptr);
  }
  return 0;
}

}  // namespace gamatr::tool
