#include "monitor/live.h"

#include <cstdio>
#include <sstream>

#include "bus/metrics.h"

namespace gamatr::monitor {

std::string EscapeLabel(const std::string& v) {
  std::string out;
  for (char c : v) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string SanitiseMetricName(const std::string& n) {
  std::string out;
  for (char c : n) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
              (c >= '0' && c <= '9') || c == '_' || c == ':';
    out += ok ? c : '_';
  }
  if (out.empty() || (out[0] >= '0' && out[0] <= '9')) out = "_" + out;
  return out;
}

void LiveState::OnMetric(const msg::Metric& m) {
  namespace mt = bus::metrics;
  namespace lb = bus::metrics::label;
  if (m.source() == mt::kLearner) {
    run_ = mt::Label(m, lb::kRun);
    algo_ = mt::Label(m, lb::kAlgo);
    scenario_ = mt::Label(m, lb::kScenario);
    if (m.name() == mt::kMeanEpisodeReward) {
      uav_reward_[mt::Uav(m)] = m.value();
    } else if (m.name() == mt::kRejectedMessages) {
      rejected_[{m.source(), mt::Label(m, lb::kTopic),
                 mt::Label(m, lb::kReason)}] = m.value();
    } else if (m.name() != mt::kRunConfig) {
      learner_[m.name()] = m.value();
    }
  } else if (m.source() == mt::kLauncher && m.name() == mt::kProcessRestarts) {
    restarts_[mt::Label(m, lb::kProcess)] = m.value();
  } else if (mt::IsSimSource(m.source())) {
    if (m.name() == mt::kEpisodeReward) {
      const int uav = mt::Uav(m);
      auto& [step, sum] = sim_reward_[uav];
      if (m.step() > step || sim_reward_n_[uav] == 0) {
        step = m.step();
        sum = 0;
        sim_reward_n_[uav] = 0;
      }
      sum += m.value();
      ++sim_reward_n_[uav];
    } else if (m.name() == mt::kRolloutEnvStepsPerS) {
      sim_speed_[m.source()] = m.value();
    } else if (m.name() == mt::kRejectedMessages) {
      rejected_[{m.source(), mt::Label(m, lb::kTopic),
                 mt::Label(m, lb::kReason)}] = m.value();
    }
  }
}

void LiveState::OnHello(const std::string& key, const msg::Hello* h) {
  if (!h) {
    sims_.erase(key);
  } else if (h->role() == "sim") {
    sims_.insert(key);
  }
}

std::string LiveState::Prometheus() const {
  std::ostringstream o;
  o.precision(17);
  const std::string base = "run=\"" + EscapeLabel(run_) + "\",algo=\"" +
                           EscapeLabel(algo_) + "\",scenario=\"" +
                           EscapeLabel(scenario_) + "\"";
  o << "# HELP gamatr_mean_episode_reward Mean episode reward per UAV of the "
       "last iteration.\n"
    << "# TYPE gamatr_mean_episode_reward gauge\n";
  for (const auto& [uav, v] : uav_reward_) {
    o << "gamatr_mean_episode_reward{" << base << ",uav=\"" << uav << "\"} "
      << v << "\n";
  }
  auto gauge = [&](const char* name, const char* help, const std::string& key) {
    auto it = learner_.find(key);
    if (it == learner_.end()) return;
    o << "# HELP " << name << " " << help << "\n# TYPE " << name << " gauge\n"
      << name << "{" << base << "} " << it->second << "\n";
  };
  gauge("gamatr_samples_per_second",
        "UAV-steps per second of the last iteration.",
        bus::metrics::kSamplesPerS);
  gauge("gamatr_policy_version", "Version of the policy the learner publishes.",
        bus::metrics::kPolicyVersion);
  gauge("gamatr_critic_loss", "Critic loss of the last update.",
        bus::metrics::kCriticLoss);
  if (learner_.count(bus::metrics::kIterations)) {
    o << "# HELP gamatr_iterations_total Training iterations completed.\n"
      << "# TYPE gamatr_iterations_total counter\n"
      << "gamatr_iterations_total{" << base << "} "
      << learner_.at(bus::metrics::kIterations) << "\n";
  }
  o << "# HELP gamatr_connected_sims Sims alive on the bus.\n# TYPE "
       "gamatr_connected_sims gauge\n"
    << "gamatr_connected_sims " << sims_.size() << "\n";
  o << "# HELP gamatr_sim_env_steps_per_second Rollout speed of each sim's "
       "last episode.\n"
    << "# TYPE gamatr_sim_env_steps_per_second gauge\n";
  for (const auto& [src, v] : sim_speed_) {
    o << "gamatr_sim_env_steps_per_second{source=\"" << EscapeLabel(src)
      << "\"} " << v << "\n";
  }
  if (!restarts_.empty()) {
    o << "# HELP gamatr_process_restarts_total Restarts of a crashed process "
         "by the launcher.\n"
      << "# TYPE gamatr_process_restarts_total counter\n";
    for (const auto& [process, n] : restarts_) {
      o << "gamatr_process_restarts_total{process=\"" << EscapeLabel(process)
        << "\"} " << n << "\n";
    }
  }
  o << "# HELP gamatr_rejected_messages_total Samples dropped on receipt, "
       "per receiving process, topic and reason.\n"
    << "# TYPE gamatr_rejected_messages_total counter\n";
  for (const auto& [k, n] : rejected_) {
    const auto& [process, topic, reason] = k;
    o << "gamatr_rejected_messages_total{process=\"" << EscapeLabel(process)
      << "\",topic=\"" << EscapeLabel(topic) << "\",reason=\""
      << EscapeLabel(reason) << "\"} " << n << "\n";
  }
  return o.str();
}

std::string LiveState::Text() const {
  std::ostringstream o;
  char buf[256];
  o << "gamatr  run " << (run_.empty() ? "?" : run_) << "  algo " << algo_
    << "  scenario " << scenario_ << "\n";
  // Values not seen yet show as "-".
  auto get = [&](const char* k) -> std::string {
    auto it = learner_.find(k);
    if (it == learner_.end()) return "-";
    std::snprintf(buf, sizeof buf, "%.0f", it->second);
    return buf;
  };
  o << "iterations " << get(bus::metrics::kIterations) << "   policy version "
    << get(bus::metrics::kPolicyVersion) << "   samples/s "
    << get(bus::metrics::kSamplesPerS) << "   sims " << sims_.size() << "\n";
  o << "\n  UAV   learner mean episode reward   latest sim episode reward "
       "(mean over envs)\n";
  for (const auto& [uav, v] : uav_reward_) {
    std::string sim = "-";
    auto it = sim_reward_.find(uav);
    auto n = sim_reward_n_.find(uav);
    if (it != sim_reward_.end() && n != sim_reward_n_.end() && n->second > 0) {
      std::snprintf(buf, sizeof buf, "%.1f", it->second.second / n->second);
      sim = buf;
    }
    std::snprintf(buf, sizeof buf, "  %3d   %28.1f   %28s\n", uav, v,
                  sim.c_str());
    o << buf;
  }
  double rej = 0;
  for (const auto& [k, n] : rejected_) rej += n;
  std::snprintf(buf, sizeof buf, "%.0f", rej);
  o << "\nrejected messages " << buf << " (all processes)\n";
  return o.str();
}

}  // namespace gamatr::monitor
