// The gamatr topics: names, QoS classes, schemas. QoS of every class is
// built in one place (qos.cc) and documented there.
// Thread safety: constants and pure functions.
#ifndef GAMATR_BUS_TOPICS_H_
#define GAMATR_BUS_TOPICS_H_

#include <google/protobuf/message.h>

#include <cstdint>
#include <string>
#include <vector>

namespace gamatr::bus {

// Version of the envelope payload schemas (proto/gamatr.proto); a reader
// drops samples with another version.
constexpr uint32_t kSchemaVersion = 2;

enum class QosClass {
  kPairing,     // reliable, keep-last deep enough for one step of every agent
  kTrajectory,  // reliable, keep-all with bounded resources: writers block
  kLatched,     // weights, control: reliable, transient-local, last per key
  kMetrics,     // reliable, transient-local, short history per key
  kHeartbeat,  // hello / heartbeat: reliable, transient-local, liveliness lease
  kProbe,      // ping / pong / throughput: reliable, keep-last 1 / keep-all
  kBulk,       // throughput test: reliable keep-all, large samples
};

// "pairing", "trajectory", "latched", "metrics", "heartbeat", "probe", "bulk".
const char* QosClassName(QosClass q);

// One row of the topic table: everything both ends of a topic agree on.
struct TopicInfo {
  const char* name;  // base name; the full DDS name is "<prefix>_<name>"
  QosClass qos;
  // The schema: the default instance of the protobuf message carried.
  const google::protobuf::Message* prototype;
  // Only the learner writes it (policy weights, run control): the DDS
  // Security permissions of every other identity deny its publication
  // (deploy/pki.sh reads this from `gamatr-bus topics`).
  bool learner_only = false;
  // The schema's protobuf full name.
  const std::string& schema() const;
};

// Every gamatr topic.
const std::vector<TopicInfo>& AllTopics();
// Looks up by base name; nullptr if unknown.
const TopicInfo* FindTopic(const std::string& name);

// Base names.
constexpr const char* kPairingTopic = "pairing";
constexpr const char* kTrajectoryTopic = "trajectory";
constexpr const char* kWeightsTopic = "weights";
constexpr const char* kControlTopic = "control";
constexpr const char* kMetricsTopic = "metrics";
constexpr const char* kHelloTopic = "hello";
// Every process's Hello heartbeat period, seconds (liveliness itself is
// automatic; the heartbeat carries a sim's slot and a monitor's receipt).
constexpr double kHelloPeriodS = 2.0;
// Samples of the metrics topic kept per key (source/name) for late
// joiners: a monitor restarted within this many iterations misses nothing.
constexpr int kMetricsKeepLast = 256;
constexpr const char* kTraceTopic = "trace";
constexpr const char* kPingTopic = "ping";
constexpr const char* kPongTopic = "pong";
constexpr const char* kBulkTopic = "bulk";
// The endpoint names (BusOptions::endpoint_name) of a recorder's readers
// (gamatr-bus record) begin with this. A run started with recorders to
// wait for (msg::RunConfig.recorders) holds each process's first
// publication on a topic until that many recorder readers have matched it:
// the latched topics serve a late match only their last sample per key,
// and the volatile ones nothing sent before the match.
constexpr const char* kRecorderEndpointPrefix = "recorder/";

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_TOPICS_H_
