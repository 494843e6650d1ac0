// The metrics of a run on the metrics topic, one definition for the
// publishers (learner, sims) and the monitor: sources, names and label keys.
// (deploy/gamatr-launch publishes kProcessRestarts through gamatr-bus.)
// Thread safety: constants and pure functions.
#ifndef GAMATR_BUS_METRICS_H_
#define GAMATR_BUS_METRICS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "gamatr.pb.h"

namespace gamatr::bus::metrics {

// Sources.
constexpr const char* kLearner = "learner";
constexpr const char* kLauncher = "launcher";
// A sim's source: "sim/<worker>/<agent>".
std::string SimSource(uint32_t worker, uint32_t agent);
bool IsSimSource(const std::string& source);

// Label keys.
namespace label {
constexpr const char* kRun = "run";
constexpr const char* kAlgo = "algo";
constexpr const char* kScenario = "scenario";
constexpr const char* kSeed = "seed";
constexpr const char* kUav = "uav";  // 1-based
constexpr const char* kWorker = "worker";
constexpr const char* kEnv = "env";  // env id
constexpr const char* kPolicyVersion = "policy_version";
constexpr const char* kTopic = "topic";
constexpr const char* kProcess = "process";
constexpr const char* kReason = "reason";  // bus::RejectReasons() labels
constexpr const char* kFile = "file";      // kCheckpointFile, kJournalFile
}  // namespace label
// Values of label::kFile.
constexpr const char* kCheckpointFile = "checkpoint";
constexpr const char* kJournalFile = "journal";

// Learner metrics (labels run, algo, scenario, seed).
constexpr const char* kRunConfig = "run_config";  // labels: the whole config
constexpr const char* kMeanEpisodeReward = "mean_episode_reward";  // + uav
constexpr const char* kSamplesPerS = "samples_per_s";
// Episodes' worth of env-steps in the iteration's batch (T x E / T_max):
// summed over a run's iterations, the episodes it has played.
constexpr const char* kIterationEpisodes = "iteration_episodes";
constexpr const char* kPolicyVersion = "policy_version";
constexpr const char* kIterations = "iterations";
constexpr const char* kConnectedSims = "connected_sims";
constexpr const char* kUpdateSeconds = "update_seconds";  // histogram
// Trajectory segment publish-to-receive time (histogram; the publisher's
// and the learner's wall clocks, so across hosts it includes their skew).
constexpr const char* kTrajectoryLatencySeconds = "trajectory_latency_seconds";
constexpr const char* kCriticLoss = "critic_loss";
constexpr const char* kDiscardedGroups = "discarded_groups";
constexpr const char* kStaleSegments = "stale_segments";
// Writes of the learner's files that failed (full or read-only disk), label
// file: the checkpoint (the last good one stays) or the metrics journal.
constexpr const char* kWriteFailures = "write_failures";
// Samples dropped on receipt (learner and sims), labels topic and reason.
constexpr const char* kRejectedMessages = "rejected_messages";
// Sim metrics (labels run, worker, uav, policy_version; per env: + env).
constexpr const char* kEpisodeReward = "episode_reward";
constexpr const char* kOwnEpisodeReward = "own_episode_reward";
constexpr const char* kMeanRateMbps = "mean_rate_mbps";
constexpr const char* kFairnessStdMbps = "fairness_std_mbps";
constexpr const char* kGusServed = "gus_served";
constexpr const char* kRolloutEnvStepsPerS = "rollout_env_steps_per_s";
// One lockstep step of the sim's agent: its turns plus the env step, waits
// for the other agents' pairings included (histogram).
constexpr const char* kStepSeconds = "step_seconds";
// Launcher metrics (labels run, process).
constexpr const char* kProcessRestarts = "process_restarts";

// How a metric of the topic is exposed to Prometheus by the monitor.
enum class Kind { kGauge, kCounter, kHistogram };
struct Definition {
  const char* name;     // on the metrics topic
  const char* exposed;  // Prometheus family name; null: not exposed
  Kind kind;
  const char* help;
  std::vector<const char*> labels;  // label keys copied onto the series
  // The Prometheus label that carries the sample's source; null: none.
  const char* source_label;
  std::vector<double> bounds;  // histogram bucket upper bounds, ascending
};
// Every metric of the topic, in publishing order of sources.
const std::vector<Definition>& Definitions();
// The definition of `name`, or null.
const Definition* Find(const std::string& name);

// Families the monitor derives itself (not from the metrics topic).
constexpr const char* kExposedConnectedSims = "gamatr_connected_sims";
// Records the monitor received but could not write yet (a full or
// read-only disk), kept to be written again; and those it dropped.
constexpr const char* kExposedUnwrittenRecords =
    "gamatr_monitor_unwritten_records";
constexpr const char* kExposedDroppedRecords =
    "gamatr_monitor_dropped_records_total";

// A publisher's histogram of one metric: cumulative since construction.
// Thread safety: not thread-safe.
class Histogram {
 public:
  explicit Histogram(const char* name);  // name must have a histogram entry
  void Observe(double v);
  // Fills m's histogram and sets m's value to the mean of the observations
  // since the previous Fill (the last mean if there were none).
  void Fill(msg::Metric* m);
  uint64_t count() const { return count_; }

 private:
  const Definition* def_;
  std::vector<uint64_t> counts_;
  double sum_ = 0, window_sum_ = 0, last_mean_ = 0;
  uint64_t count_ = 0, window_count_ = 0;
};

// A label's value ("" if absent), and the uav label as a number (0 if
// absent).
std::string Label(const msg::Metric& m, const char* key);
int Uav(const msg::Metric& m);

}  // namespace gamatr::bus::metrics

#endif  // GAMATR_BUS_METRICS_H_
