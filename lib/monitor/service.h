// MonitorService: the monitor's logic over bus::Transport (as SimWorker and
// LearnerService are the sim's and the learner's), so it runs over DDS in
// gamatr-monitor and in one process in its tests.
//
// It records every metric (one SQLite transaction per received batch) and
// every episode trace, keeps the live state (a Prometheus registry and the
// text view), serves the HTTP views (/metrics, the dashboard's assets,
// /api/...; each JSON view computed once per recorded batch however many
// dashboards poll it), and publishes its Hello: its receipt, per run the
// last learner iteration whose metrics it has committed, on every change
// and every heartbeat period. On stop it records what the bus still
// delivers (up to drain_s) before it returns.
// Thread safety: Open and Run from one thread; Serve (the HTTP handler) is
// called from the server's threads and takes the state lock.
#ifndef GAMATR_MONITOR_SERVICE_H_
#define GAMATR_MONITOR_SERVICE_H_

#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "bus/dispatch.h"
#include "bus/transport.h"
#include "common/status.h"
#include "gamatr.pb.h"
#include "monitor/http.h"
#include "monitor/live.h"
#include "monitor/recorder.h"

namespace gamatr::monitor {

struct MonitorServiceOptions {
  std::string db = "gamatr-monitor.db";  // SQLite file, appended to
  std::string http_host = "127.0.0.1";
  int http_port = 8080;  // 0: any free port (see MonitorService::http_port)
  // Static pages by path, e.g. "/" -> the dashboard (kept out of this
  // library: the Chart.js source is large).
  struct Asset {
    std::string content_type;
    std::string body;
  };
  std::map<std::string, Asset> assets;
  double drain_s = 30;  // on stop, record what still arrives, at most this long
  Status Validate() const;
};

// What a monitor receives -> its live state and (if `rec`) its database.
// Used by MonitorService and by `gamatr-monitor follow` (no database).
// Thread safety: one thread.
class MonitorFeed {
 public:
  // Records kept unwritten at most (metrics and traces); beyond it the
  // oldest are dropped, counted and their iterations logged.
  static constexpr size_t kMaxBacklog = 200000;

  MonitorFeed(LiveState* live, Recorder* rec, size_t max_backlog = kMaxBacklog);
  Status Subscribe(bus::Transport* t) { return dispatch_.Subscribe(t); }
  // Hellos and metrics to the live state; metrics (one transaction) and
  // traces to the recorder; the transport's rejected counts to the live
  // state. What the recorder cannot write (a full or read-only disk) is
  // kept, in order, and written first by a later Take; the start and the
  // end of a run of failures are logged (an error is returned only by the
  // dispatch).
  Status Take(std::vector<bus::Incoming>* in, const bus::Transport& t);
  size_t backlog() const { return metrics_.size() + traces_.size(); }
  int64_t dropped() const { return dropped_; }
  // Logs, per run, the iterations of the backlog's records as `what`
  // (the monitor's exit with records unwritten).
  void LogBacklog(const char* what) const;

 private:
  // Writes the backlog, oldest first; false while the recorder fails.
  bool WriteBacklog(Status* error);
  void DropOldest();

  LiveState* live_;
  Recorder* rec_;
  bus::Dispatcher dispatch_;
  std::deque<msg::Metric> metrics_;  // received, not yet written
  std::deque<msg::EpisodeTrace> traces_;
  size_t max_backlog_;
  int64_t dropped_ = 0;
  bool failing_ = false;
};

class MonitorService {
 public:
  MonitorService(const MonitorServiceOptions& options, bus::Transport* t);
  // Subscribes, opens the database and starts serving HTTP.
  Status Open();
  // Records until `stop`, then drains.
  Status Run(const std::atomic<bool>& stop);
  // The HTTP views (what the server calls).
  HttpResponse Serve(const std::string& path);
  int http_port() const { return http_.port(); }
  const std::string& instance() const { return hello_.instance(); }

 private:
  Status SayHello();

  MonitorServiceOptions opt_;
  bus::Transport* t_;
  std::mutex mu_;  // live_, rec_, views_, generation_: feed vs. HTTP threads
  LiveState live_;
  Recorder rec_;
  MonitorFeed feed_;
  uint64_t generation_ = 0;  // received batches
  struct CachedView {
    uint64_t generation = 0;
    std::string body;
  };
  std::map<std::string, CachedView> views_;
  msg::Hello hello_;
  double last_hello_ = -1;
  HttpServer http_;  // last: stopped first, before the state it reads goes
};

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_SERVICE_H_
