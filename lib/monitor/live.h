// LiveState: the latest value of everything a live view shows, fed from the
// metrics / hello topics; rendered as Prometheus text exposition or JSON.
// Thread safety: not thread-safe.
#ifndef GAMATR_MONITOR_LIVE_H_
#define GAMATR_MONITOR_LIVE_H_

#include <map>
#include <set>
#include <string>
#include <tuple>

#include "gamatr.pb.h"

namespace gamatr::monitor {

class LiveState {
 public:
  void OnMetric(const msg::Metric& m);
  void OnHello(const std::string& key, const msg::Hello* hello);  // null: gone
  // This monitor's own count of samples of `topic` dropped for `reason`.
  void SetRejected(const std::string& topic, const std::string& reason,
                   uint64_t n) {
    rejected_[{"monitor", topic, reason}] = static_cast<double>(n);
  }

  // Prometheus text format 0.0.4.
  std::string Prometheus() const;
  // One screen of text for `follow`.
  std::string Text() const;

 private:
  std::map<std::string, double> learner_;  // name -> latest value
  std::map<int, double> uav_reward_;  // uav -> learner's mean episode reward
  std::map<int, std::pair<int64_t, double>> sim_reward_;  // uav -> (step, sum)
  std::map<int, int> sim_reward_n_;
  std::map<std::string, double> sim_speed_;  // source -> env-steps/s
  std::map<std::string, double> restarts_;   // process -> launcher restarts
  std::set<std::string> sims_;
  // (process, topic, reason) -> samples dropped on receipt; process is
  // "monitor", "learner" or a sim's source.
  std::map<std::tuple<std::string, std::string, std::string>, double> rejected_;
  std::string run_, algo_, scenario_;
};

// Escapes a Prometheus label value (backslash, quote, newline).
std::string EscapeLabel(const std::string& v);
// Replaces characters outside [a-zA-Z0-9_:] with '_' (and a leading digit).
std::string SanitiseMetricName(const std::string& n);

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_LIVE_H_
