#include "monitor/http_bench.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

namespace gamatr::monitor {

Status HttpBenchOptions::Validate() const {
  if (port < 1 || port > 65535)
    return Status::InvalidArgument("--port: must be in [1, 65535]");
  if (path.empty() || path[0] != '/')
    return Status::InvalidArgument("--path: must start with '/'");
  if (clients < 1 || clients > 1000)
    return Status::InvalidArgument("--clients: must be in [1, 1000]");
  if (requests < 1 || requests > 1000000)
    return Status::InvalidArgument("--requests: must be in [1, 1000000]");
  return Status::Ok();
}

Status RunHttpBench(const HttpBenchOptions& o, HttpBenchResult* out) {
  GAMATR_RETURN_IF_ERROR(o.Validate());
  using Clock = std::chrono::steady_clock;
  struct PerClient {
    std::vector<double> ms;
    int64_t failed = 0;
    double bytes = 0;
  };
  std::vector<PerClient> per(static_cast<size_t>(o.clients));
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < o.clients; ++i) {
    threads.emplace_back([&o, &p = per[static_cast<size_t>(i)]] {
      httplib::Client c(o.host, o.port);
      c.set_keep_alive(true);
      c.set_tcp_nodelay(true);
      c.set_read_timeout(30, 0);
      p.ms.reserve(static_cast<size_t>(o.requests));
      for (int k = 0; k < o.requests; ++k) {
        const auto a = Clock::now();
        auto r = c.Get(o.path);
        const double ms =
            std::chrono::duration<double, std::milli>(Clock::now() - a).count();
        if (r && r->status == 200) {
          p.ms.push_back(ms);
          p.bytes += static_cast<double>(r->body.size());
        } else {
          ++p.failed;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  HttpBenchResult r;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  std::vector<double> all;
  double bytes = 0;
  for (const PerClient& p : per) {
    all.insert(all.end(), p.ms.begin(), p.ms.end());
    r.failed += p.failed;
    bytes += p.bytes;
  }
  r.served = static_cast<int64_t>(all.size());
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    const auto at = [&all](double q) {
      const size_t i = static_cast<size_t>(
          std::ceil(q * static_cast<double>(all.size())) - 1);
      return all[std::min(i, all.size() - 1)];
    };
    r.p50_ms = at(0.50);
    r.p90_ms = at(0.90);
    r.p99_ms = at(0.99);
    r.max_ms = all.back();
    r.bytes_per_response = bytes / static_cast<double>(all.size());
  }
  *out = r;
  return Status::Ok();
}

}  // namespace gamatr::monitor
