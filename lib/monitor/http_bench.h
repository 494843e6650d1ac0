// A load generator for the monitor's HTTP views: C clients at once, each
// on its own keep-alive connection, each sending R GETs of a path; the
// latency of every request, as percentiles.
// Thread safety: RunHttpBench starts and joins its own threads.
#ifndef GAMATR_MONITOR_HTTP_BENCH_H_
#define GAMATR_MONITOR_HTTP_BENCH_H_

#include <string>

#include "common/status.h"

namespace gamatr::monitor {

struct HttpBenchOptions {
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string path = "/metrics";
  int clients = 50;    // connections at once
  int requests = 100;  // per client
  Status Validate() const;
};

struct HttpBenchResult {
  int64_t served = 0;  // 200 responses
  int64_t failed = 0;  // errors and other statuses
  double seconds = 0;  // wall time of the whole run
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
  double bytes_per_response = 0;
};

Status RunHttpBench(const HttpBenchOptions& options, HttpBenchResult* out);

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_HTTP_BENCH_H_
