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

#include "bus/transport.h"
#include "common/cli.h"
#include "common/process.h"
#include "monitor/chartjs.h"
#include "monitor/dashboard.h"
#include "monitor/http.h"
#include "monitor/http_bench.h"
#include "monitor/import.h"
#include "monitor/live.h"
#include "monitor/recorder.h"
#include "monitor/service.h"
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

int RunBenchHttp(const mon::HttpBenchOptions& hb) {
  mon::HttpBenchResult r;
  Status s = mon::RunHttpBench(hb, &r);
  if (!s.ok()) return Fail(s, 2);
  std::printf(
      "bench-http: %s, %d clients x %d requests: %lld served, %lld failed, "
      "%.0f requests/s, %.0f B per response, latency ms p50 %.2f p90 %.2f "
      "p99 %.2f max %.2f\n",
      hb.path.c_str(), hb.clients, hb.requests,
      static_cast<long long>(r.served), static_cast<long long>(r.failed),
      static_cast<double>(r.served) / r.seconds, r.bytes_per_response, r.p50_ms,
      r.p90_ms, r.p99_ms, r.max_ms);
  return r.failed == 0 ? 0 : 1;
}

int RunImport(const std::string& grid, const std::string& db) {
  mon::Recorder rec;
  mon::ImportStats st;
  Status s = mon::Recorder::Open(db, &rec);
  if (s.ok()) s = mon::ImportGrid(grid, &rec, &st);
  if (!s.ok()) return Fail(s, 2);
  std::printf(
      "import: %d runs, %lld reward samples, %d traces, %lld episode rewards "
      "from %s into %s\n",
      st.runs, static_cast<long long>(st.metrics), st.traces,
      static_cast<long long>(st.episodes), grid.c_str(), db.c_str());
  return 0;
}

int RunReport(const std::string& db, const std::string& out) {
  mon::Recorder rec;
  Status s = mon::Recorder::Open(db, &rec);
  if (s.ok()) s = mon::WriteReport(rec, out);
  if (!s.ok()) return Fail(s, 2);
  std::printf(
      "report: %s/table.md %s/table.csv %s/curves.png %s/boxplot.png "
      "%s/trajectory.png\n",
      out.c_str(), out.c_str(), out.c_str(), out.c_str(), out.c_str());
  return 0;
}

// A transport on the run's bus; the exit code on failure in *code.
std::unique_ptr<bus::DdsTransport> OpenBus(
    const gamatr::services::BusFlags& flags, int* code) {
  std::unique_ptr<bus::DdsTransport> t;
  Status s = bus::DdsTransport::Open(flags.Options(), &t);
  if (!s.ok())
    *code = Fail(s, s.code() == Status::Code::kInvalidArgument ? 2 : 1);
  return t;
}

// The live terminal view, no database.
int RunFollow(const gamatr::services::BusFlags& flags, double refresh,
              const std::atomic<bool>& stop) {
  int code = 0;
  std::unique_ptr<bus::DdsTransport> t = OpenBus(flags, &code);
  if (!t) return code;
  mon::LiveState live;
  mon::MonitorFeed feed(&live, nullptr);
  Status s = feed.Subscribe(t.get());
  if (!s.ok()) return Fail(s);
  auto last = std::chrono::steady_clock::now() - std::chrono::hours(1);
  while (!stop) {
    std::vector<bus::Incoming> in;
    s = t->Receive(&in, 0.2);
    if (s.ok()) s = feed.Take(&in, *t);
    if (!s.ok()) return Fail(s);
    auto now = std::chrono::steady_clock::now();
    if (now - last >= std::chrono::duration<double>(refresh)) {
      std::printf("\033[H\033[2J%s", live.Text().c_str());
      std::fflush(stdout);
      last = now;
    }
  }
  return 0;
}

int RunRecord(mon::MonitorServiceOptions mo,
              const gamatr::services::BusFlags& flags,
              const std::atomic<bool>& stop) {
  int code = 0;
  std::unique_ptr<bus::DdsTransport> t = OpenBus(flags, &code);
  if (!t) return code;
  const std::string html = "text/html; charset=utf-8";
  mo.assets = {
      {"/", {html, kDashboardHtml}},
      {"/index.html", {html, kDashboardHtml}},
      {"/chart.js", {"application/javascript; charset=utf-8", kChartJs}}};
  mon::MonitorService service(mo, t.get());
  Status s = service.Open();
  if (!s.ok()) return Fail(s, 2);
  std::printf(
      "gamatr-monitor: recording into %s; dashboard http://%s:%d/ metrics "
      "http://%s:%d/metrics\n",
      mo.db.c_str(), mo.http_host.c_str(), service.http_port(),
      mo.http_host.c_str(), service.http_port());
  std::fflush(stdout);
  s = service.Run(stop);
  return s.ok() ? 0 : Fail(s);
}

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-monitor: records and shows a gamatr run"};
  gamatr::services::BusFlags bus_flags;
  mon::MonitorServiceOptions mo;
  std::string db = mo.db, out_dir = "report", grid;
  double refresh = 1.0;
  CLI::App* record = app.add_subcommand(
      "record", "record into SQLite and serve HTTP views (default)");
  bus_flags.Add(record);
  record->add_option("--db", mo.db, "SQLite file (appended to)");
  record
      ->add_option("--http-port", mo.http_port,
                   "HTTP port on --http-host (0: any)")
      ->check(CLI::Range(0, 65535));
  record->add_option("--http-host", mo.http_host, "HTTP listen address");
  CLI::App* follow = app.add_subcommand("follow", "live terminal view");
  bus_flags.Add(follow);
  follow->add_option("--refresh", refresh, "seconds between redraws");
  CLI::App* report =
      app.add_subcommand("report", "the paper's table and figures");
  report->add_option("--db", db, "SQLite file")->required();
  report->add_option("--out", out_dir, "output folder");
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
  if (*bench_http) return RunBenchHttp(hb);
  if (*import) return RunImport(grid, db);
  const std::atomic<bool>& stop = gamatr::services::InstallStopSignals();
  if (*report) return RunReport(db, out_dir);
  if (*follow) return RunFollow(bus_flags, refresh, stop);
  return RunRecord(mo, bus_flags, stop);
}
