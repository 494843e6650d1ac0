#include "monitor/live.h"

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

#include <cstdio>
#include <sstream>
#include <vector>

#include "bus/metrics.h"

namespace gamatr::monitor {

namespace mt = bus::metrics;
namespace lb = bus::metrics::label;

struct LiveState::Exposition {
  prometheus::Registry registry;
  std::map<std::string, prometheus::Family<prometheus::Gauge>*> gauges;
  std::map<std::string, prometheus::Family<prometheus::Counter>*> counters;
  std::map<std::string, prometheus::Family<prometheus::Histogram>*> histograms;
  prometheus::Gauge* connected_sims = nullptr;
  prometheus::Gauge* unwritten = nullptr;
  prometheus::Counter* dropped = nullptr;

  Exposition() {
    for (const mt::Definition& d : mt::Definitions()) {
      if (!d.exposed) continue;
      switch (d.kind) {
        case mt::Kind::kGauge:
          gauges[d.name] =
              &prometheus::BuildGauge().Name(d.exposed).Help(d.help).Register(
                  registry);
          break;
        case mt::Kind::kCounter:
          counters[d.name] =
              &prometheus::BuildCounter().Name(d.exposed).Help(d.help).Register(
                  registry);
          break;
        case mt::Kind::kHistogram:
          histograms[d.name] = &prometheus::BuildHistogram()
                                    .Name(d.exposed)
                                    .Help(d.help)
                                    .Register(registry);
          break;
      }
    }
    connected_sims = &prometheus::BuildGauge()
                          .Name(mt::kExposedConnectedSims)
                          .Help("Sims alive on the bus.")
                          .Register(registry)
                          .Add({});
    unwritten = &prometheus::BuildGauge()
                     .Name(mt::kExposedUnwrittenRecords)
                     .Help(
                         "Records received and not yet written to the "
                         "database (kept to be written again).")
                     .Register(registry)
                     .Add({});
    dropped = &prometheus::BuildCounter()
                   .Name(mt::kExposedDroppedRecords)
                   .Help(
                       "Records the monitor dropped unwritten (its "
                       "backlog was full); its log names their iterations.")
                   .Register(registry)
                   .Add({});
  }

  // A published total: counters only go up, so a smaller total (its
  // publisher restarted) starts the series again.
  void SetCounter(const std::string& name, const prometheus::Labels& labels,
                  double total) {
    auto& fam = *counters.at(name);
    prometheus::Counter* c = &fam.Add(labels);
    if (total < c->Value()) {
      fam.Remove(c);
      c = &fam.Add(labels);
    }
    c->Increment(total - c->Value());
  }

  // A publisher's counts since it started replace the series.
  void SetHistogram(const mt::Definition& d, const prometheus::Labels& labels,
                    const msg::HistogramCounts& h) {
    if (static_cast<size_t>(h.counts_size()) != d.bounds.size() + 1) return;
    auto& fam = *histograms.at(d.name);
    fam.Remove(&fam.Add(labels, d.bounds));
    std::vector<double> counts(h.counts().begin(), h.counts().end());
    fam.Add(labels, d.bounds).ObserveMultiple(counts, h.sum());
  }

  void OnMetric(const msg::Metric& m) {
    const mt::Definition* d = mt::Find(m.name());
    if (!d || !d->exposed) return;
    prometheus::Labels labels;
    for (const char* key : d->labels) labels[key] = mt::Label(m, key);
    if (d->source_label) labels[d->source_label] = m.source();
    switch (d->kind) {
      case mt::Kind::kGauge:
        gauges.at(d->name)->Add(labels).Set(m.value());
        break;
      case mt::Kind::kCounter:
        SetCounter(d->name, labels, m.value());
        break;
      case mt::Kind::kHistogram:
        if (m.has_histogram()) SetHistogram(*d, labels, m.histogram());
        break;
    }
  }
};

LiveState::LiveState() : prom_(new Exposition) {}
LiveState::~LiveState() = default;

void LiveState::SetRejected(const std::string& topic, const std::string& reason,
                            uint64_t n) {
  rejected_[{"monitor", topic, reason}] = static_cast<double>(n);
  prom_->SetCounter(
      mt::kRejectedMessages,
      {{lb::kProcess, "monitor"}, {lb::kTopic, topic}, {lb::kReason, reason}},
      static_cast<double>(n));
}

void LiveState::SetRecordBacklog(uint64_t unwritten, uint64_t dropped) {
  unwritten_ = unwritten;
  dropped_ = dropped;
  prom_->unwritten->Set(static_cast<double>(unwritten));
  prom_->dropped->Increment(static_cast<double>(dropped) -
                            prom_->dropped->Value());
}

void LiveState::OnMetric(const msg::Metric& m) {
  prom_->OnMetric(m);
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
  prom_->connected_sims->Set(static_cast<double>(sims_.size()));
}

std::string LiveState::Prometheus() const {
  return prometheus::TextSerializer().Serialize(prom_->registry.Collect());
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
  if (unwritten_ > 0 || dropped_ > 0)
    o << "records not written yet " << unwritten_ << ", dropped " << dropped_
      << "\n";
  return o.str();
}

}  // namespace gamatr::monitor
