// LiveState: the latest value of everything a live view shows, fed from the
// metrics / hello topics. The Prometheus side is a prometheus-cpp registry
// whose families come from bus::metrics::Definitions(); /metrics is that
// registry serialised by the library. Text() is the terminal view.
// Thread safety: not thread-safe (the registry itself is, but OnMetric
// replaces series and must not interleave with a scrape).
#ifndef GAMATR_MONITOR_LIVE_H_
#define GAMATR_MONITOR_LIVE_H_

#include <map>
#include <memory>
#include <set>
#include <string>
#include <tuple>

#include "gamatr.pb.h"

namespace gamatr::monitor {

class LiveState {
 public:
  LiveState();
  ~LiveState();
  LiveState(const LiveState&) = delete;
  LiveState& operator=(const LiveState&) = delete;

  void OnMetric(const msg::Metric& m);
  void OnHello(const std::string& key, const msg::Hello* hello);  // null: gone
  // This monitor's own count of samples of `topic` dropped for `reason`.
  void SetRejected(const std::string& topic, const std::string& reason,
                   uint64_t n);

  // Records received and not written yet, and dropped (MonitorFeed).
  void SetRecordBacklog(uint64_t unwritten, uint64_t dropped);

  // Prometheus text format 0.0.4.
  std::string Prometheus() const;
  // One screen of text for `follow`.
  std::string Text() const;

 private:
  struct Exposition;  // the registry and its families
  std::unique_ptr<Exposition> prom_;
  std::map<std::string, double> learner_;  // name -> latest value
  std::map<int, double> uav_reward_;  // uav -> learner's mean episode reward
  std::map<int, std::pair<int64_t, double>> sim_reward_;  // uav -> (step, sum)
  std::map<int, int> sim_reward_n_;
  std::set<std::string> sims_;
  // (process, topic, reason) -> samples dropped on receipt; process is
  // "monitor", "learner" or a sim's source.
  std::map<std::tuple<std::string, std::string, std::string>, double> rejected_;
  std::string run_, algo_, scenario_;
  uint64_t unwritten_ = 0, dropped_ = 0;
};

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_LIVE_H_
