#include "bus/topics.h"

#include "gamatr.pb.h"

namespace gamatr::bus {

const std::vector<TopicInfo>& AllTopics() {
  static const std::vector<TopicInfo> k = {
      {kPairingTopic, QosClass::kPairing,
       &msg::PairingBroadcast::default_instance()},
      {kTrajectoryTopic, QosClass::kTrajectory,
       &msg::TrajectorySegment::default_instance()},
      {kWeightsTopic, QosClass::kLatched,
       &msg::PolicyWeights::default_instance(), true},
      {kControlTopic, QosClass::kLatched, &msg::Control::default_instance(),
       true},
      {kMetricsTopic, QosClass::kMetrics, &msg::Metric::default_instance()},
      {kHelloTopic, QosClass::kHeartbeat, &msg::Hello::default_instance()},
      {kTraceTopic, QosClass::kLatched, &msg::EpisodeTrace::default_instance()},
      {kPingTopic, QosClass::kProbe, &msg::Probe::default_instance()},
      {kPongTopic, QosClass::kProbe, &msg::Probe::default_instance()},
      {kBulkTopic, QosClass::kBulk, &msg::PolicyWeights::default_instance()},
  };
  return k;
}

const char* QosClassName(QosClass q) {
  switch (q) {
    case QosClass::kPairing:
      return "pairing";
    case QosClass::kTrajectory:
      return "trajectory";
    case QosClass::kLatched:
      return "latched";
    case QosClass::kMetrics:
      return "metrics";
    case QosClass::kHeartbeat:
      return "heartbeat";
    case QosClass::kProbe:
      return "probe";
    case QosClass::kBulk:
      return "bulk";
  }
  return "?";
}

const std::string& TopicInfo::schema() const {
  return prototype->GetDescriptor()->full_name();
}

const TopicInfo* FindTopic(const std::string& name) {
  for (const TopicInfo& t : AllTopics()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace gamatr::bus
