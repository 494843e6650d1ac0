#include "monitor/service.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <map>
#include <set>
#include <utility>

#include "bus/metrics.h"
#include "bus/topics.h"
#include "common/clock.h"
#include "common/instance.h"
#include "monitor/views.h"

namespace gamatr::monitor {

namespace {

// The receipt's publish timeout: a Hello is small and latched.
constexpr double kHelloPublishTimeoutS = 1.0;

// The JSON views, each computed from the database.
const std::map<std::string, std::string (*)(const Recorder&)>& JsonViews() {
  static const std::map<std::string, std::string (*)(const Recorder&)> kViews =
      {{"/api/curves", &CurvesJson},
       {"/api/groups", &GroupsJson},
       {"/api/box", &BoxJson},
       {"/api/trace", &TraceJson}};
  return kViews;
}

}  // namespace

Status MonitorServiceOptions::Validate() const {
  if (db.empty()) return Status::InvalidArgument("db: must not be empty");
  if (http_port < 0 || http_port > 65535)
    return Status::InvalidArgument("http_port: must be in [0, 65535]");
  if (!(drain_s >= 0) || drain_s > 3600)
    return Status::InvalidArgument("drain: must be in [0, 3600] s");
  return Status::Ok();
}

MonitorFeed::MonitorFeed(LiveState* live, Recorder* rec, size_t max_backlog)
    : live_(live), rec_(rec), max_backlog_(max_backlog) {
  dispatch_
      .On<msg::Hello>(bus::kHelloTopic,
                      [this](const std::string& key, msg::Hello* h) {
                        live_->OnHello(key, h);  // nullptr: gone
                        return Status::Ok();
                      })
      .On<msg::Metric>(bus::kMetricsTopic,
                       [this](const std::string&, msg::Metric* m) {
                         if (m == nullptr) return Status::Ok();
                         live_->OnMetric(*m);
                         if (rec_ != nullptr) metrics_.push_back(std::move(*m));
                         return Status::Ok();
                       })
      .On<msg::EpisodeTrace>(bus::kTraceTopic,
                             [this](const std::string&, msg::EpisodeTrace* t) {
                               if (t != nullptr && rec_ != nullptr)
                                 traces_.push_back(std::move(*t));
                               return Status::Ok();
                             });
}

bool MonitorFeed::WriteBacklog(Status* error) {
  while (!traces_.empty()) {
    *error = rec_->RecordTrace(traces_.front());
    if (!error->ok()) return false;
    traces_.pop_front();
  }
  if (metrics_.empty()) return true;
  std::vector<const msg::Metric*> batch;
  batch.reserve(metrics_.size());
  for (const msg::Metric& m : metrics_) batch.push_back(&m);
  *error = rec_->RecordMetrics(batch);  // one transaction: all or none
  if (!error->ok()) return false;
  metrics_.clear();
  return true;
}

namespace {

using RunIterations = std::map<std::string, std::set<int64_t>>;

void Note(const msg::Metric& m, RunIterations* out) {
  (*out)[bus::metrics::Label(m, bus::metrics::label::kRun)].insert(m.step());
}
void Note(const msg::EpisodeTrace& t, RunIterations* out) {
  (*out)[t.run()].insert(t.iteration());
}

// "2-40, 45, 50-51".
std::string Ranges(const std::set<int64_t>& steps) {
  std::string out;
  for (auto it = steps.begin(); it != steps.end();) {
    const int64_t first = *it;
    int64_t last = first;
    for (++it; it != steps.end() && *it == last + 1; ++it) last = *it;
    out += (out.empty() ? "" : ", ") + std::to_string(first);
    if (last != first) out += "-" + std::to_string(last);
  }
  return out;
}

void Log(const RunIterations& its, const std::string& what) {
  for (const auto& [run, steps] : its)
    spdlog::error("monitor: {} of run '{}', iterations {}", what, run,
                  Ranges(steps));
}

}  // namespace

void MonitorFeed::DropOldest() {
  RunIterations lost;
  while (backlog() > max_backlog_) {
    ++dropped_;
    if (!traces_.empty()) {
      Note(traces_.front(), &lost);
      traces_.pop_front();
    } else {
      Note(metrics_.front(), &lost);
      metrics_.pop_front();
    }
  }
  Log(lost, "backlog full (" + std::to_string(max_backlog_) +
                " records): dropped unwritten records");
}

void MonitorFeed::LogBacklog(const char* what) const {
  RunIterations its;
  for (const auto& m : metrics_) Note(m, &its);
  for (const auto& t : traces_) Note(t, &its);
  Log(its, what);
}

Status MonitorFeed::Take(std::vector<bus::Incoming>* in,
                         const bus::Transport& t) {
  GAMATR_RETURN_IF_ERROR(dispatch_.Dispatch(in));
  Status error;
  if (rec_ != nullptr) {
    const size_t kept = backlog();
    if (WriteBacklog(&error)) {
      if (failing_)
        spdlog::info(
            "monitor: the database is written again ({} records "
            "kept meanwhile)",
            kept);
      failing_ = false;
    } else {
      DropOldest();
      if (!failing_)
        spdlog::error(
            "monitor: {}; keeping what is not written ({} records) "
            "to write it again",
            error.message(), backlog());
      failing_ = true;
    }
    live_->SetRecordBacklog(backlog(), static_cast<uint64_t>(dropped_));
  }
  for (const auto& [topic, rc] : t.Rejected()) {
    for (const bus::RejectReason& r : bus::RejectReasons())
      live_->SetRejected(topic, r.label, rc.of(r.reason));
  }
  return Status::Ok();
}

MonitorService::MonitorService(const MonitorServiceOptions& o,
                               bus::Transport* t)
    : opt_(o), t_(t), feed_(&live_, &rec_) {
  hello_.set_role("monitor");
  hello_.set_instance(MakeInstanceId("monitor"));
  hello_.set_pid(::getpid());
  hello_.set_host(HostName());
  hello_.set_start_time(WallSeconds());
}

Status MonitorService::Open() {
  GAMATR_RETURN_IF_ERROR(opt_.Validate());
  GAMATR_RETURN_IF_ERROR(feed_.Subscribe(t_));
  GAMATR_RETURN_IF_ERROR(Recorder::Open(opt_.db, &rec_));
  GAMATR_RETURN_IF_ERROR(t_->Advertise(bus::kHelloTopic));
  return http_.Listen(opt_.http_host, opt_.http_port,
                      [this](const std::string& path) { return Serve(path); });
}

HttpResponse MonitorService::Serve(const std::string& path) {
  HttpResponse r;
  std::lock_guard<std::mutex> lock(mu_);
  const auto& json = JsonViews();
  if (path == "/metrics") {
    r.content_type = "text/plain; version=0.0.4; charset=utf-8";
    r.body = live_.Prometheus();
  } else if (auto a = opt_.assets.find(path); a != opt_.assets.end()) {
    r.content_type = a->second.content_type;
    r.body = a->second.body;
  } else if (auto v = json.find(path); v != json.end()) {
    r.content_type = "application/json";
    auto it = views_.find(path);
    if (it == views_.end() || it->second.generation != generation_) {
      it = views_
               .insert_or_assign(path, CachedView{generation_, v->second(rec_)})
               .first;
    }
    r.body = it->second.body;
  } else if (path == "/api/live") {
    r.body = live_.Text();
  } else {
    r.status = 404;
    r.body = "not found\n";
  }
  return r;
}

Status MonitorService::SayHello() {
  const auto& recorded = rec_.recorded_iterations();
  auto* out = hello_.mutable_monitor()->mutable_recorded_iterations();
  const std::map<std::string, int64_t> sent(out->begin(), out->end());
  const double now = MonotonicSeconds();
  if (sent == recorded && now - last_hello_ < bus::kHelloPeriodS)
    return Status::Ok();
  for (const auto& [run, it] : recorded) (*out)[run] = it;
  hello_.set_sequence(hello_.sequence() + 1);
  last_hello_ = now;
  return t_->Publish(bus::kHelloTopic, hello_.instance(), hello_,
                     kHelloPublishTimeoutS);
}

Status MonitorService::Run(const std::atomic<bool>& stop) {
  while (!stop) {
    std::vector<bus::Incoming> in;
    GAMATR_RETURN_IF_ERROR(t_->Receive(&in, 0.05));
    std::lock_guard<std::mutex> lock(mu_);
    if (!in.empty()) ++generation_;
    Status s = feed_.Take(&in, *t_);
    if (!s.ok()) spdlog::error("monitor: {}", s.message());
    GAMATR_RETURN_IF_ERROR(SayHello());
  }
  http_.Stop();
  // What the bus has delivered (and acknowledged to its writers, which may
  // be gone by now) is recorded before exit.
  const double until = MonotonicSeconds() + opt_.drain_s;
  for (;;) {
    std::vector<bus::Incoming> in;
    GAMATR_RETURN_IF_ERROR(t_->Receive(&in, 0.1));
    if (in.empty() || MonotonicSeconds() > until) break;
    std::lock_guard<std::mutex> lock(mu_);
    ++generation_;
    Status s = feed_.Take(&in, *t_);
    if (!s.ok()) spdlog::error("monitor: {}", s.message());
  }
  // The database may have space again by now.
  for (int tries = 0; feed_.backlog() > 0 && tries < 3; ++tries) {
    std::vector<bus::Incoming> none;
    std::lock_guard<std::mutex> lock(mu_);
    (void)feed_.Take(&none, *t_);
  }
  if (feed_.backlog() > 0) feed_.LogBacklog("not recorded (exit)");
  return Status::Ok();
}

}  // namespace gamatr::monitor
