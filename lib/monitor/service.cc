#include "monitor/service.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <utility>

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

MonitorFeed::MonitorFeed(LiveState* live, Recorder* rec)
    : live_(live), rec_(rec) {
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
                         batch_.push_back(m);
                         return Status::Ok();
                       })
      .On<msg::EpisodeTrace>(bus::kTraceTopic,
                             [this](const std::string&, msg::EpisodeTrace* t) {
                               if (t == nullptr || rec_ == nullptr)
                                 return Status::Ok();
                               Status s = rec_->RecordTrace(*t);
                               if (!s.ok() && record_status_.ok())
                                 record_status_ = s;
                               return Status::Ok();
                             });
}

Status MonitorFeed::Take(std::vector<bus::Incoming>* in,
                         const bus::Transport& t) {
  batch_.clear();
  record_status_ = Status::Ok();
  GAMATR_RETURN_IF_ERROR(dispatch_.Dispatch(in));
  if (rec_ != nullptr) {
    Status s = rec_->RecordMetrics(batch_);
    if (!s.ok() && record_status_.ok()) record_status_ = s;
  }
  batch_.clear();  // the pointers are into `in`
  for (const auto& [topic, rc] : t.Rejected()) {
    for (const bus::RejectReason& r : bus::RejectReasons())
      live_->SetRejected(topic, r.label, rc.of(r.reason));
  }
  return record_status_;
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
  return Status::Ok();
}

}  // namespace gamatr::monitor
