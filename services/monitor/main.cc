// gamatr-monitor: records every metric of a run and serves live views.
//   record  (default) metrics, episodes and traces into SQLite; HTTP on
//           localhost: /metrics (Prometheus), / (dashboard), /api/...
//   follow  a live terminal view, no database
//   report  the paper's table and figures from a recorded database
//   import  an experiment grid's records into a database (monitor/import.h)
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>

#include "bus/transport.h"
#include "common/cli.h"
#include "common/clock.h"
#include "common/process.h"
#include "monitor/chartjs.h"
#include "monitor/dashboard.h"
#include "monitor/http.h"
#include "monitor/http_bench.h"
#include "monitor/import.h"
#include "monitor/live.h"
#include "monitor/recorder.h"
#include "monitor/views.h"
#include "services/common_flags.h"

namespace {
namespace mon = gamatr::monitor;
namespace bus = gamatr::bus;
using gamatr::Status;

int Fail(const Status& s, int code = 1) {
  std::fprintf(stderr, "gamatr-monitor: error: %s\n", s.message().c_str());
  return code;
}

Status Subscribe(bus::Transport* t) {
  for (const char* topic :
       {bus::kMetricsTopic, bus::kHelloTopic, bus::kTraceTopic}) {
    GAMATR_RETURN_IF_ERROR(t->Subscribe(topic));
  }
  return Status::Ok();
}

void Feed(std::vector<bus::Incoming>& in, mon::LiveState* live,
          mon::Recorder* rec, bus::Transport* t) {
  std::vector<const gamatr::msg::Metric*> metrics;  // one transaction
  for (auto& m : in) {
    if (m.topic == bus::kHelloTopic) {
      live->OnHello(
          m.key, m.valid ? static_cast<const gamatr::msg::Hello*>(m.msg.get())
                         : nullptr);
    } else if (m.topic == bus::kMetricsTopic && m.valid) {
      const auto& metric = static_cast<const gamatr::msg::Metric&>(*m.msg);
      live->OnMetric(metric);
      metrics.push_back(&metric);
    } else if (m.topic == bus::kTraceTopic && m.valid && rec) {
      Status s = rec->RecordTrace(
          static_cast<const gamatr::msg::EpisodeTrace&>(*m.msg));
      if (!s.ok()) spdlog::error("monitor: {}", s.message());
    }
  }
  if (rec) {
    Status s = rec->RecordMetrics(metrics);
    if (!s.ok()) spdlog::error("monitor: {}", s.message());
  }
  for (const auto& [topic, rc] : t->Rejected()) {
    for (const bus::RejectReason& r : bus::RejectReasons())
      live->SetRejected(topic, r.label, rc.of(r.reason));
  }
}

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-monitor: records and shows a gamatr run"};
  gamatr::services::BusFlags bus_flags;
  std::string db = "gamatr-monitor.db", http_host = "127.0.0.1",
              out_dir = "report";
  int http_port = 8080;
  double refresh = 1.0;
  CLI::App* record = app.add_subcommand(
      "record", "record into SQLite and serve HTTP views (default)");
  bus_flags.Add(record);
  record->add_option("--db", db, "SQLite file (appended to)");
  record->add_option("--http-port", http_port,
                     "HTTP port on --http-host (0: any)");
  record->add_option("--http-host", http_host, "HTTP listen address");
  CLI::App* follow = app.add_subcommand("follow", "live terminal view");
  bus_flags.Add(follow);
  follow->add_option("--refresh", refresh, "seconds between redraws");
  CLI::App* report =
      app.add_subcommand("report", "the paper's table and figures");
  report->add_option("--db", db, "SQLite file")->required();
  report->add_option("--out", out_dir, "output folder");
  std::string grid;
  CLI::App* import = app.add_subcommand(
      "import", "an experiment grid's records into a database");
  import->add_option("--grid", grid, "gamatr-experiment run --out folder")
      ->required();
  import->add_option("--db", db, "SQLite file (appended to)")->required();
  mon::HttpBenchOptions hb;
  CLI::App* bench_http = app.add_subcommand(
      "bench-http", "load a running monitor's HTTP views; latency percentiles");
  bench_http->add_option("--host", hb.host, "monitor address");
  bench_http->add_option("--port", hb.port, "monitor HTTP port");
  bench_http->add_option("--path", hb.path, "path to GET");
  bench_http->add_option("--clients", hb.clients, "connections at once");
  bench_http->add_option("--requests", hb.requests, "GETs per connection");
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  if (*bench_http) {
    mon::HttpBenchResult r;
    Status s = mon::RunHttpBench(hb, &r);
    if (!s.ok()) return Fail(s, 2);
    std::printf(
        "bench-http: %s, %d clients x %d requests: %lld served, %lld failed, "
        "%.0f requests/s, %.0f B per response, latency ms p50 %.2f p90 %.2f "
        "p99 %.2f max %.2f\n",
        hb.path.c_str(), hb.clients, hb.requests,
        static_cast<long long>(r.served), static_cast<long long>(r.failed),
        static_cast<double>(r.served) / r.seconds, r.bytes_per_response,
        r.p50_ms, r.p90_ms, r.p99_ms, r.max_ms);
    return r.failed == 0 ? 0 : 1;
  }
  if (*import) {
    mon::Recorder rec;
    mon::ImportStats st;
    Status s = mon::Recorder::Open(db, &rec);
    if (s.ok()) s = mon::ImportGrid(grid, &rec, &st);
    if (!s.ok()) return Fail(s, 2);
    std::printf("import: %d runs, %lld reward samples from %s into %s\n",
                st.runs, static_cast<long long>(st.metrics), grid.c_str(),
                db.c_str());
    return 0;
  }
  const std::atomic<bool>& stop = gamatr::services::InstallStopSignals();

  if (*report) {
    mon::Recorder rec;
    Status s = mon::Recorder::Open(db, &rec);
    if (s.ok()) s = mon::WriteReport(rec, out_dir);
    if (!s.ok()) return Fail(s, 2);
    std::printf(
        "report: %s/table.md %s/table.csv %s/curves.png %s/boxplot.png "
        "%s/trajectory.png\n",
        out_dir.c_str(), out_dir.c_str(), out_dir.c_str(), out_dir.c_str(),
        out_dir.c_str());
    return 0;
  }
  std::unique_ptr<bus::DdsTransport> t;
  Status s = bus::DdsTransport::Open(bus_flags.Options(), &t);
  if (!s.ok())
    return Fail(s, s.code() == Status::Code::kInvalidArgument ? 2 : 1);
  s = Subscribe(t.get());
  if (!s.ok()) return Fail(s);
  mon::LiveState live;
  if (*follow) {
    auto last = std::chrono::steady_clock::now() - std::chrono::hours(1);
    while (!stop) {
      std::vector<bus::Incoming> in;
      s = t->Receive(&in, 0.2);
      if (!s.ok()) return Fail(s);
      Feed(in, &live, nullptr, t.get());
      auto now = std::chrono::steady_clock::now();
      if (now - last >= std::chrono::duration<double>(refresh)) {
        std::printf("\033[H\033[2J%s", live.Text().c_str());
        std::fflush(stdout);
        last = now;
      }
    }
    return 0;
  }
  mon::Recorder rec;
  s = mon::Recorder::Open(db, &rec);
  if (!s.ok()) return Fail(s, 2);
  // The HTTP threads read what this thread records: both under state_mu.
  // A JSON view is computed once per change of the database (generation
  // counts the batches recorded) however many dashboards poll it.
  std::mutex state_mu;
  uint64_t generation = 0;
  struct CachedView {
    uint64_t generation = 0;
    std::string body;
  };
  std::map<std::string, CachedView> views;
  const std::map<std::string, std::string (*)(const mon::Recorder&)>
      json_views = {{"/api/curves", &mon::CurvesJson},
                    {"/api/groups", &mon::GroupsJson},
                    {"/api/box", &mon::BoxJson},
                    {"/api/trace", &mon::TraceJson}};
  mon::HttpServer http;
  s = http.Listen(http_host, http_port, [&](const std::string& path) {
    mon::HttpResponse r;
    std::lock_guard<std::mutex> lock(state_mu);
    if (path == "/metrics") {
      r.content_type = "text/plain; version=0.0.4; charset=utf-8";
      r.body = live.Prometheus();
    } else if (path == "/" || path == "/index.html") {
      r.content_type = "text/html; charset=utf-8";
      r.body = kDashboardHtml;
    } else if (path == "/chart.js") {
      r.content_type = "application/javascript; charset=utf-8";
      r.body = kChartJs;
    } else if (auto v = json_views.find(path); v != json_views.end()) {
      r.content_type = "application/json";
      auto it = views.find(path);
      if (it == views.end() || it->second.generation != generation) {
        it =
            views.insert_or_assign(path, CachedView{generation, v->second(rec)})
                .first;
      }
      r.body = it->second.body;
    } else if (path == "/api/live") {
      r.body = live.Text();
    } else {
      r.status = 404;
      r.body = "not found\n";
    }
    return r;
  });
  if (!s.ok()) return Fail(s, 2);
  std::printf(
      "gamatr-monitor: recording into %s; dashboard http://%s:%d/ metrics "
      "http://%s:%d/metrics\n",
      db.c_str(), http_host.c_str(), http.port(), http_host.c_str(),
      http.port());
  std::fflush(stdout);
  // The monitor's Hello is its receipt: what it has committed, per run.
  s = t->Advertise(bus::kHelloTopic);
  if (!s.ok()) return Fail(s);
  gamatr::msg::Hello hello;
  hello.set_role("monitor");
  hello.set_instance("monitor-" + gamatr::HostName() + "-" +
                     std::to_string(::getpid()));
  hello.set_pid(::getpid());
  hello.set_host(gamatr::HostName());
  hello.set_start_time(gamatr::WallSeconds());
  double last_hello = -1;
  auto say_hello = [&]() -> Status {
    const auto& recorded = rec.recorded_iterations();
    auto* out = hello.mutable_monitor()->mutable_recorded_iterations();
    const std::map<std::string, int64_t> sent(out->begin(), out->end());
    const bool changed = sent != recorded;
    const double now = gamatr::MonotonicSeconds();
    if (!changed && now - last_hello < 2.0) return Status::Ok();
    for (const auto& [run, it] : recorded) (*out)[run] = it;
    hello.set_sequence(hello.sequence() + 1);
    last_hello = now;
    return t->Publish(bus::kHelloTopic, hello.instance(), hello, 1.0);
  };
  while (!stop) {
    std::vector<bus::Incoming> in;
    s = t->Receive(&in, 0.05);
    if (!s.ok()) return Fail(s);
    std::lock_guard<std::mutex> lock(state_mu);
    if (!in.empty()) ++generation;
    Feed(in, &live, &rec, t.get());
    s = say_hello();
    if (!s.ok()) return Fail(s);
  }
  http.Stop();
  // What the bus has delivered (and acknowledged to its writers, which may
  // be gone by now) is recorded before exit.
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    std::vector<bus::Incoming> in;
    s = t->Receive(&in, 0.1);
    if (!s.ok()) return Fail(s);
    if (in.empty() || std::chrono::steady_clock::now() > until) break;
    Feed(in, &live, &rec, t.get());
  }
  return 0;
}
