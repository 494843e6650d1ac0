#include "bus/metrics.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace gamatr::bus::metrics {

namespace {

const std::vector<const char*> kRunLabels = {label::kRun, label::kAlgo,
                                             label::kScenario};
const std::vector<const char*> kSimLabels = {label::kRun, label::kWorker,
                                             label::kUav};
// Bucket bounds, seconds: a lockstep step (0.1 ms .. 1 s), a segment's
// transit, a trust-region update (50 ms .. 1 min).
const std::vector<double> kStepBounds = {0.0001, 0.00025, 0.0005, 0.001,
                                         0.0025, 0.005,   0.01,   0.025,
                                         0.05,   0.1,     0.25,   1};
const std::vector<double> kLatencyBounds = {
    0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
    0.025,  0.05,    0.1,    0.25,  0.5,    1,     2.5};
const std::vector<double> kUpdateBounds = {0.05, 0.1, 0.25, 0.5, 1,
                                           2.5,  5,   10,   30,  60};

std::vector<Definition> MakeDefinitions() {
  using K = Kind;
  std::vector<const char*> uav = kRunLabels;
  uav.push_back(label::kUav);
  const std::vector<const char*> reject = {label::kTopic, label::kReason};
  std::vector<const char*> file = kRunLabels;
  file.push_back(label::kFile);
  return {
      // Learner.
      {kRunConfig,
       nullptr,
       K::kGauge,
       "The run's configuration.",
       {},
       nullptr,
       {}},
      {kMeanEpisodeReward,
       "gamatr_mean_episode_reward",
       K::kGauge,
       "Mean episode reward per UAV of the last iteration.",
       uav,
       nullptr,
       {}},
      {kSamplesPerS,
       "gamatr_samples_per_second",
       K::kGauge,
       "UAV-steps per second of the last iteration.",
       kRunLabels,
       nullptr,
       {}},
      {kIterationEpisodes,
       "gamatr_iteration_episodes",
       K::kGauge,
       "Episodes' worth of env-steps in the last iteration's batch.",
       kRunLabels,
       nullptr,
       {}},
      {kPolicyVersion,
       "gamatr_policy_version",
       K::kGauge,
       "Version of the policy the learner publishes.",
       kRunLabels,
       nullptr,
       {}},
      {kIterations,
       "gamatr_iterations_total",
       K::kCounter,
       "Training iterations completed.",
       kRunLabels,
       nullptr,
       {}},
      {kConnectedSims,
       nullptr,
       K::kGauge,
       "Sims the learner has heard from.",
       {},
       nullptr,
       {}},
      {kUpdateSeconds, "gamatr_update_seconds", K::kHistogram,
       "Time of one learner update (critic and every agent's step).",
       kRunLabels, nullptr, kUpdateBounds},
      {kTrajectoryLatencySeconds, "gamatr_trajectory_latency_seconds",
       K::kHistogram,
       "Trajectory segment time from the sim's publish to the learner's "
       "receipt (wall clocks).",
       kRunLabels, nullptr, kLatencyBounds},
      {kCriticLoss,
       "gamatr_critic_loss",
       K::kGauge,
       "Critic loss of the last update.",
       kRunLabels,
       nullptr,
       {}},
      {kDiscardedGroups,
       "gamatr_discarded_groups_total",
       K::kCounter,
       "Rollout groups discarded because a sim was lost.",
       kRunLabels,
       nullptr,
       {}},
      {kStaleSegments,
       "gamatr_stale_segments_total",
       K::kCounter,
       "Trajectory segments of an older iteration dropped.",
       kRunLabels,
       nullptr,
       {}},
      // Learner and sims.
      {kWriteFailures,
       "gamatr_write_failures_total",
       K::kCounter,
       "The learner's checkpoint or metrics-journal writes that failed.",
       file,
       nullptr,
       {}},
      {kRejectedMessages,
       "gamatr_rejected_messages_total",
       K::kCounter,
       "Samples dropped on receipt, per receiving process, topic and reason.",
       reject,
       label::kProcess,
       {}},
      // Sims.
      {kEpisodeReward,
       nullptr,
       K::kGauge,
       "Summed reward of an episode.",
       {},
       nullptr,
       {}},
      {kOwnEpisodeReward,
       nullptr,
       K::kGauge,
       "The agent's own objective over an episode.",
       {},
       nullptr,
       {}},
      {kMeanRateMbps,
       nullptr,
       K::kGauge,
       "Mean GU rate of an episode.",
       {},
       nullptr,
       {}},
      {kFairnessStdMbps,
       nullptr,
       K::kGauge,
       "GU rate spread of an episode.",
       {},
       nullptr,
       {}},
      {kGusServed,
       nullptr,
       K::kGauge,
       "GUs served at an episode's end.",
       {},
       nullptr,
       {}},
      {kRolloutEnvStepsPerS,
       "gamatr_sim_env_steps_per_second",
       K::kGauge,
       "Rollout speed of each sim's last window.",
       {},
       "source",
       {}},
      {kStepSeconds, "gamatr_step_seconds", K::kHistogram,
       "Time of one lockstep step of a sim's agent, waits for the other "
       "agents included.",
       kSimLabels, nullptr, kStepBounds},
      // Launcher.
      {kProcessRestarts,
       "gamatr_process_restarts_total",
       K::kCounter,
       "Restarts of a crashed process by the launcher.",
       {label::kProcess},
       nullptr,
       {}},
  };
}

}  // namespace

const std::vector<Definition>& Definitions() {
  static const std::vector<Definition> kDefs = MakeDefinitions();
  return kDefs;
}

const Definition* Find(const std::string& name) {
  for (const Definition& d : Definitions())
    if (name == d.name) return &d;
  return nullptr;
}

Histogram::Histogram(const char* name) : def_(Find(name)) {
  if (!def_ || def_->kind != Kind::kHistogram)
    throw std::logic_error(std::string("not a histogram metric: ") + name);
  counts_.assign(def_->bounds.size() + 1, 0);
}

void Histogram::Observe(double v) {
  const auto it = std::lower_bound(def_->bounds.begin(), def_->bounds.end(), v);
  ++counts_[static_cast<size_t>(it - def_->bounds.begin())];
  sum_ += v;
  window_sum_ += v;
  ++count_;
  ++window_count_;
}

void Histogram::Fill(msg::Metric* m) {
  if (window_count_ > 0) last_mean_ = window_sum_ / window_count_;
  window_sum_ = 0;
  window_count_ = 0;
  m->set_value(last_mean_);
  msg::HistogramCounts* h = m->mutable_histogram();
  h->clear_counts();
  for (uint64_t c : counts_) h->add_counts(c);
  h->set_sum(sum_);
}

std::string SimSource(uint32_t worker, uint32_t agent) {
  return "sim/" + std::to_string(worker) + "/" + std::to_string(agent);
}

bool IsSimSource(const std::string& source) {
  return source.rfind("sim/", 0) == 0;
}

std::string Label(const msg::Metric& m, const char* key) {
  auto it = m.labels().find(key);
  return it == m.labels().end() ? std::string() : it->second;
}

int Uav(const msg::Metric& m) {
  return std::atoi(Label(m, label::kUav).c_str());
}

}  // namespace gamatr::bus::metrics
