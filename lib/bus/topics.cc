#include "bus/topics.h"

namespace gamatr::bus {

const std::vector<TopicInfo>& AllTopics() {
  static const std::vector<TopicInfo> k = {
      {kPairingTopic, QosClass::kPairing, "gamatr.msg.PairingBroadcast"},
      {kTrajectoryTopic, QosClass::kTrajectory, "gamatr.msg.TrajectorySegment"},
      {kWeightsTopic, QosClass::kLatched, "gamatr.msg.PolicyWeights"},
      {kControlTopic, QosClass::kLatched, "gamatr.msg.Control"},
      {kMetricsTopic, QosClass::kMetrics, "gamatr.msg.Metric"},
      {kHelloTopic, QosClass::kHeartbeat, "gamatr.msg.Hello"},
      {kTraceTopic, QosClass::kLatched, "gamatr.msg.EpisodeTrace"},
      {kPingTopic, QosClass::kProbe, "gamatr.msg.Probe"},
      {kPongTopic, QosClass::kProbe, "gamatr.msg.Probe"},
      {kBulkTopic, QosClass::kBulk, "gamatr.msg.PolicyWeights"},
  };
  return k;
}

const TopicInfo* FindTopic(const std::string& name) {
  for (const TopicInfo& t : AllTopics()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace gamatr::bus
