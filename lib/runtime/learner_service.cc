#include "runtime/learner_service.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "bus/metrics.h"
#include "common/blas.h"
#include "common/clock.h"
#include "common/instance.h"
#include "env/env.h"
#include "rl/imitation.h"
#include "rl/source.h"
#include "runtime/epoch_file.h"
#include "runtime/protocol.h"

namespace gamatr::runtime {

namespace metrics = bus::metrics;

Status LearnerServiceOptions::Validate() const {
  GAMATR_RETURN_IF_ERROR(train.Validate());
  if (train.stagger)
    return Status::InvalidArgument(
        "train.stagger: the in-process trainer's option; the process set's "
        "workers step every env in the learner's one window");
  if (iterations < 0)
    return Status::InvalidArgument("iterations: must be >= 0");
  if (checkpoint_every < 1)
    return Status::InvalidArgument("checkpoint_every: must be >= 1");
  if (!(iteration_timeout_s > 0))
    return Status::InvalidArgument("iteration_timeout: must be > 0");
  if (min_workers < 1)
    return Status::InvalidArgument("min_workers: must be >= 1");
  if (!(sim_timeout_s > 0))
    return Status::InvalidArgument("sim_timeout: must be > 0");
  if (!(metrics_drain_s >= 0) || metrics_drain_s > 86400)
    return Status::InvalidArgument("metrics_drain: must be in [0, 86400] s");
  if (standby && checkpoint.empty())
    return Status::InvalidArgument(
        "standby: needs a checkpoint (the active learner's) to resume from");
  if (!(probe_s >= 0) || probe_s > 60)
    return Status::InvalidArgument("probe: must be in [0, 60] s");
  if (!(learner_timeout_s > bus::kHelloPeriodS) || learner_timeout_s > 3600) {
    char why[128];
    std::snprintf(why, sizeof why,
                  "learner_timeout: must be in (%g, 3600] s (a learner's "
                  "Hellos come every %g s)",
                  bus::kHelloPeriodS, bus::kHelloPeriodS);
    return Status::InvalidArgument(why);
  }
  if (run.recorders < 0 || run.recorders > kMaxRecorders)
    return Status::InvalidArgument("recorders: must be in [0, " +
                                   std::to_string(kMaxRecorders) + "]");
  if (!(recorder_wait_s > 0) || recorder_wait_s > 3600)
    return Status::InvalidArgument("recorder_wait: must be in (0, 3600] s");
  env::EnvParams p;
  return env::MakeParams(run.scenario, run.env, &p);
}

bool LearnerService::Ready(const Group& g) const {
  for (const auto& key : g.slots) {
    if (key.empty()) return false;
    auto it = sims_.find(key);
    if (it == sims_.end() || !it->second.confirmed) return false;
  }
  return true;
}

void LearnerService::ReformGroups() {
  std::map<int, std::vector<int>> open;  // K -> workers with vacancies
  for (const auto& [w, g] : groups_) {
    for (const auto& key : g.slots) {
      if (key.empty()) {
        open[g.K].push_back(w);
        break;
      }
    }
  }
  for (const auto& [K, workers] : open) {
    size_t lo = 0, hi = workers.size();
    while (hi > 0 && lo < hi - 1) {
      Group& dst = groups_[workers[lo]];
      Group& src = groups_[workers[hi - 1]];
      int vacancy = -1, member = -1;
      for (size_t a = 0; a < dst.slots.size() && vacancy < 0; ++a)
        if (dst.slots[a].empty()) vacancy = static_cast<int>(a);
      if (vacancy < 0) {
        ++lo;
        continue;
      }
      for (size_t a = 0; a < src.slots.size(); ++a) {
        if (src.slots[a].empty()) continue;
        if (member < 0 || static_cast<int>(a) == vacancy)
          member = static_cast<int>(a);
      }
      if (member < 0) {
        --hi;
        continue;
      }
      const std::string key = src.slots[member];
      src.slots[member].clear();
      dst.slots[vacancy] = key;
      src.synced_through = -1;
      dst.synced_through = -1;
      SimInfo& info = sims_[key];
      info.worker = workers[lo];
      info.agent = vacancy;
      info.confirmed = false;
      assign_dirty_ = true;
      spdlog::info(
          "learner: sim {} -> worker {} agent {} (K={}, moved from group {})",
          key, workers[lo], vacancy, K, workers[hi - 1]);
    }
  }
  for (auto it = groups_.begin(); it != groups_.end();) {
    bool empty = true;
    for (const auto& key : it->second.slots) empty &= key.empty();
    const bool running = active_.count(it->first) && !broken_.count(it->first);
    if (empty && !running) {
      it = groups_.erase(it);
      assign_dirty_ = true;
    } else {
      ++it;
    }
  }
}

void LearnerService::NoteFormedGroups() {
  for (auto& [w, g] : groups_) {
    const bool ready = Ready(g);
    if (ready && !g.formed) {
      std::string members;
      for (const auto& key : g.slots)
        members += (members.empty() ? "" : ", ") + key;
      spdlog::info("learner: worker {} formed: {}", w, members);
    }
    g.formed = ready;
  }
}

msg::RunConfig FromTrainOptions(const RunSpec& run,
                                const rl::TrainOptions& train) {
  msg::RunConfig c;
  c.set_run(run.run);
  c.set_scenario(run.scenario);
  c.mutable_env()->insert(run.env.begin(), run.env.end());
  c.set_seed(run.seed);
  *c.mutable_actor() = rl::ActorShapeOf(train);
  c.set_turn_groups(static_cast<uint32_t>(train.turn_groups));
  c.set_turn_group_min(static_cast<uint32_t>(train.turn_group_min));
  c.set_recorders(static_cast<uint32_t>(run.recorders));
  return c;
}

LearnerService::LearnerService(const LearnerServiceOptions& o,
                               bus::Transport* t)
    : opt_(o), t_(t) {
  instance_ = MakeInstanceId("learner");
  auto on_hello = [this](const std::string& key, msg::Hello* h) {
    OnHello(key, h);  // nullptr: the sim or monitor went away
    return Status::Ok();
  };
  run_dispatch_.On<msg::Hello>(bus::kHelloTopic, on_hello)
      .On<msg::TrajectorySegment>(
          bus::kTrajectoryTopic,
          [this](const std::string&, msg::TrajectorySegment* s) {
            if (s == nullptr) return Status::Ok();
            last_progress_ = MonotonicSeconds();
            OnSegment(*s);
            return Status::Ok();
          });
  // While draining only receipts matter, not losses.
  drain_dispatch_.On<msg::Hello>(bus::kHelloTopic,
                                 [this](const std::string& key, msg::Hello* h) {
                                   if (h != nullptr) OnHello(key, h);
                                   return Status::Ok();
                                 });
}

Status LearnerService::Init() {
  GAMATR_RETURN_IF_ERROR(
      rl::Learner::Create(opt_.train, params_, opt_.run.seed, &learner_));
  const std::string blas = LoadedBlasCore();
  if (!blas.empty())
    spdlog::info("learner: OpenBLAS runs its {} kernels", blas);
  if (!opt_.checkpoint.empty() && std::filesystem::exists(opt_.checkpoint)) {
    GAMATR_RETURN_IF_ERROR(learner_->Load(opt_.checkpoint));
    last_checkpoint_ = learner_->iteration();
    spdlog::info("learner: resumed from {} at iteration {}, policy version {}",
                 opt_.checkpoint, learner_->iteration(), learner_->version());
  } else if (!opt_.train.imitate.empty()) {
    // A fresh run with train.imitate: the actors start from the built-in
    // policy (rl/imitation.h), fitted here before any weights go out.
    const double t0 = MonotonicSeconds();
    GAMATR_RETURN_IF_ERROR(rl::Imitate(params_, opt_.run.seed, learner_.get()));
    spdlog::info("learner: imitated {} for {} windows in {:.1f} s",
                 opt_.train.imitate, opt_.train.imitate_iterations,
                 MonotonicSeconds() - t0);
  }
  if (!opt_.checkpoint.empty()) {
    GAMATR_RETURN_IF_ERROR(MetricJournal::Open(
        opt_.checkpoint + ".metrics", bus::kMetricsKeepLast, &journal_));
  }
  started_ = MonotonicSeconds();
  GAMATR_RETURN_IF_ERROR(PublishWeights());
  // The run's configuration, once, as labels of a "run_config" metric (the
  // monitor's runs table records it).
  std::map<std::string, std::string> cfg;
  for (const auto& [k, v] : opt_.run.env) cfg["env." + k] = v;
  std::istringstream train(rl::DescribeTrainOptions(opt_.train));
  for (std::string line; std::getline(train, line);) {
    auto eq = line.find('=');
    if (eq != std::string::npos)
      cfg["train." + line.substr(0, eq)] = line.substr(eq + 1);
  }
  GAMATR_RETURN_IF_ERROR(PublishMetric(
      metrics::kRunConfig, static_cast<double>(learner_->iteration()), cfg));
  return PublishAssign();
}

Status LearnerService::WaitForRecorders() {
  if (opt_.run.recorders == 0) return Status::Ok();
  const double t0 = MonotonicSeconds();
  for (const char* topic :
       {bus::kWeightsTopic, bus::kControlTopic, bus::kMetricsTopic}) {
    const double left = opt_.recorder_wait_s - (MonotonicSeconds() - t0);
    const Status s =
        t_->WaitForReaders(topic, bus::kRecorderEndpointPrefix,
                           opt_.run.recorders, std::max(0.0, left));
    if (s.code() == Status::Code::kTimeout)
      return Status::Timeout("recorders: " + s.message() + " in " +
                             fmt::format("{:g}", opt_.recorder_wait_s) +
                             " s (recorder_wait)");
    GAMATR_RETURN_IF_ERROR(s.WithContext("recorders"));
  }
  spdlog::info("learner: {} recorder(s) matched in {:.2f} s",
               opt_.run.recorders, MonotonicSeconds() - t0);
  return Status::Ok();
}

Status LearnerService::PublishWeights() {
  rl::PolicyNet net;
  for (int m = 0; m < learner_->num_agents(); ++m) {
    GAMATR_RETURN_IF_ERROR(rl::CopyToPolicyNet(learner_->actor(m), &net));
    msg::PolicyWeights w =
        ToWeightsMessage(net, opt_.run.run, learner_->version(), m);
    w.set_epoch(epoch_);
    w.set_learner(instance_);
    GAMATR_RETURN_IF_ERROR(t_->Publish(bus::kWeightsTopic,
                                       opt_.run.run + "/" + std::to_string(m),
                                       w, kWeightsPublishTimeoutS));
  }
  return Status::Ok();
}

Status LearnerService::PublishAssign() {
  msg::Control c;
  c.set_run(opt_.run.run);
  c.set_kind(msg::Control::ASSIGN);
  c.set_learner(instance_);
  c.set_epoch(epoch_);
  c.set_policy_version(learner_->version());
  c.set_iteration(learner_->iteration());
  *c.mutable_run_config() = FromTrainOptions(opt_.run, opt_.train);
  for (const auto& [w, g] : groups_) {
    for (size_t a = 0; a < g.slots.size(); ++a) {
      if (g.slots[a].empty()) continue;
      auto* s = c.add_slots();
      s->set_instance(g.slots[a]);
      s->set_worker(static_cast<uint32_t>(w));
      s->set_agent(static_cast<uint32_t>(a));
    }
  }
  assign_dirty_ = false;
  return t_->Publish(bus::kControlTopic, opt_.run.run + "/assign", c,
                     kControlPublishTimeoutS);
}

Status LearnerService::PublishMetric(const std::string& name, double value,
                                     std::map<std::string, std::string> labels,
                                     metrics::Histogram* hist) {
  msg::Metric m;
  m.set_source(metrics::kLearner);
  m.set_name(name);
  m.set_step(learner_->iteration());
  m.set_wall_time(WallSeconds());
  m.set_value(value);
  if (hist) hist->Fill(&m);
  labels[metrics::label::kRun] = opt_.run.run;
  labels[metrics::label::kAlgo] = opt_.train.algo;
  labels[metrics::label::kScenario] = opt_.run.scenario;
  labels[metrics::label::kSeed] = std::to_string(opt_.run.seed);
  std::string key = std::string(metrics::kLearner) + "/" + name;
  for (const auto& [k, v] : labels) {
    (*m.mutable_labels())[k] = v;
    if (k == metrics::label::kUav || k == metrics::label::kTopic ||
        k == metrics::label::kReason || k == metrics::label::kFile)
      key += "/" + v;
  }
  if (journal_)
    GAMATR_RETURN_IF_ERROR(
        OnWrite(metrics::kJournalFile, journal_->Append(key, m)));
  return t_->Publish(bus::kMetricsTopic, key, m, kMetricPublishTimeoutS);
}

Status LearnerService::MaybeReplay() {
  if (replayed_ || !journal_) return Status::Ok();
  // A monitor reports its receipt within one heartbeat period.
  if (monitor_recorded_ < 0 &&
      MonotonicSeconds() - started_ < bus::kHelloPeriodS)
    return Status::Ok();
  replayed_ = true;
  const auto records = journal_->Since(monitor_recorded_);
  for (const MetricJournal::Record* r : records) {
    GAMATR_RETURN_IF_ERROR(t_->Publish(bus::kMetricsTopic, r->key, r->metric,
                                       kMetricPublishTimeoutS));
  }
  if (!records.empty()) {
    spdlog::info(
        "learner: published again {} metrics of iterations after {} (the "
        "monitor's receipt) from the journal",
        records.size(), monitor_recorded_);
  }
  return Status::Ok();
}

void LearnerService::OnHello(const std::string& key, const msg::Hello* h) {
  if (learners_.count(key) || (h && h->role() == "learner")) {
    OnLearnerHello(key, h);
    return;
  }
  if (!h) {  // liveliness lost or disposed
    auto it = sims_.find(key);
    if (it == sims_.end()) return;
    const SimInfo info = it->second;
    sims_.erase(it);
    spdlog::warn("learner: sim {} is gone", key);
    if (info.worker >= 0) {
      groups_[info.worker].slots[info.agent].clear();
      groups_[info.worker].synced_through = -1;
      assign_dirty_ = true;
      if (active_.count(info.worker) && !broken_.count(info.worker)) {
        broken_.insert(info.worker);
        ++stats_.discarded_groups;
        spdlog::warn(
            "learner: worker {} broke; its data of this iteration is discarded",
            info.worker);
      }
    }
    return;
  }
  if (h->role() == "monitor") {
    auto it = h->monitor().recorded_iterations().find(opt_.run.run);
    if (it != h->monitor().recorded_iterations().end())
      monitor_recorded_ = std::max(monitor_recorded_, it->second);
    return;
  }
  if (h->role() != "sim") return;
  max_epoch_seen_ = std::max<uint64_t>(max_epoch_seen_, h->slot().epoch());
  // A sim that follows a greater learner no one hears (it died before its
  // Hello came, or never said one) ignores this one until it claims above.
  if (role_ == Role::kActive && !learners_.count(h->slot().learner()) &&
      LearnerAfter(h->slot().epoch(), h->slot().learner(), epoch_, instance_)) {
    reclaim_ = true;
  }
  if (auto known = sims_.find(key); known != sims_.end()) {
    // A heartbeat: has the sim taken the slot this learner gave it?
    SimInfo& info = known->second;
    info.last_seen = MonotonicSeconds();
    info.reported = h->slot();
    info.confirmed = h->slot().learner() == instance_ && info.worker >= 0 &&
                     h->slot().worker() == static_cast<uint32_t>(info.worker) &&
                     h->slot().agent() == static_cast<uint32_t>(info.agent);
    return;
  }
  SimInfo info;
  info.K = static_cast<int>(h->sim().num_envs());
  if (info.K < 1) {
    spdlog::warn("learner: sim {} announced no env count; ignored", key);
    return;
  }
  info.last_seen = MonotonicSeconds();
  info.reported = h->slot();
  // A standby only keeps the heartbeats; it places the sims it has when it
  // becomes active.
  if (role_ == Role::kActive) Place(key, &info);
  sims_[key] = info;
}

void LearnerService::Place(const std::string& key, SimInfo* info) {
  const int M = params_.M;
  const msg::SimSlot& was = info->reported;
  if (!was.learner().empty() && was.learner() != instance_ &&
      was.agent() < static_cast<uint32_t>(M)) {
    // The slot an earlier learner gave it: the groups stay as they were.
    const int w = static_cast<int>(was.worker());
    const int a = static_cast<int>(was.agent());
    auto it = groups_.find(w);
    if (it == groups_.end()) {
      Group g;
      g.K = info->K;
      g.slots.assign(M, "");
      it = groups_.emplace(w, g).first;
    }
    if (it->second.K == info->K && it->second.slots[a].empty()) {
      it->second.slots[a] = key;
      it->second.synced_through = -1;
      info->worker = w;
      info->agent = a;
    }
  }
  // Else the vacant place of a group with the same K, else a new group.
  for (auto& [w, g] : groups_) {
    if (info->worker >= 0) break;
    if (g.K != info->K) continue;
    for (int a = 0; a < M; ++a) {
      if (g.slots[a].empty()) {
        g.slots[a] = key;
        g.synced_through = -1;
        info->worker = w;
        info->agent = a;
        break;
      }
    }
  }
  if (info->worker < 0) {
    int w = groups_.empty() ? 0 : groups_.rbegin()->first + 1;
    Group g;
    g.K = info->K;
    g.slots.assign(M, "");
    g.slots[0] = key;
    groups_[w] = g;
    info->worker = w;
    info->agent = 0;
  }
  info->confirmed = false;
  assign_dirty_ = true;
  spdlog::info("learner: sim {} -> worker {} agent {} (K={})", key,
               info->worker, info->agent, info->K);
}

void LearnerService::OnLearnerHello(const std::string& key,
                                    const msg::Hello* h) {
  if (key == instance_) return;
  if (!h) {
    auto it = learners_.find(key);
    if (it == learners_.end()) return;
    spdlog::warn("learner: learner {} is gone{}", key,
                 it->second.active ? " (it was the active one, epoch " +
                                         std::to_string(it->second.epoch) + ")"
                                   : "");
    if (finished_by_ == key) finished_ = true;
    if (it->second.active) gone_at_ = MonotonicSeconds();
    learners_.erase(it);
    return;
  }
  if (h->learner().run() != opt_.run.run) return;
  PeerLearner& p = learners_[key];
  const bool was_active = p.active;
  p.epoch = h->learner().epoch();
  p.active = h->learner().active();
  p.iteration = h->learner().iteration();
  p.since = h->start_time();
  p.follows = h->learner().follows();
  p.last_seen = MonotonicSeconds();
  max_epoch_seen_ = std::max(max_epoch_seen_, p.epoch);
  if (p.active && !was_active) {
    // A standby says at once that it follows this one (LearnerState.follows).
    if (role_ == Role::kStandby && !heard_active_) last_hello_ = -1e9;
    heard_active_ = true;
    spdlog::info("learner: learner {} is active (epoch {}, iteration {})", key,
                 p.epoch, p.iteration);
  }
  if (h->learner().finished()) finished_by_ = key;
}

std::string LearnerService::Superseder() const {
  for (const auto& [key, p] : learners_)
    if (p.active && LearnerAfter(p.epoch, key, epoch_, instance_)) return key;
  return "";
}

std::string LearnerService::Senior(bool following) const {
  for (const auto& [key, p] : learners_) {
    if (following && p.follows == 0) continue;
    if (p.since < standby_wall_ ||
        (p.since == standby_wall_ && key < instance_))
      return key;
  }
  return "";
}

Status LearnerService::PublishHello() {
  msg::Hello h;
  h.set_role("learner");
  h.set_instance(instance_);
  h.set_pid(::getpid());
  h.set_host(HostName());
  h.set_start_time(standby_wall_);  // its seniority among standbys
  h.set_sequence(++hello_seq_);
  msg::LearnerState* ls = h.mutable_learner();
  ls->set_run(opt_.run.run);
  ls->set_epoch(epoch_);
  // A learner that has completed the run is leaving: no longer active.
  const bool finished = role_ == Role::kActive && learner_ &&
                        learner_->iteration() >= opt_.iterations;
  ls->set_active(role_ == Role::kActive && !finished);
  ls->set_iteration(learner_ ? learner_->iteration() : 0);
  ls->set_finished(finished);
  if (role_ == Role::kStandby && heard_active_)
    ls->set_follows(max_epoch_seen_);
  last_hello_ = MonotonicSeconds();
  return t_->Publish(bus::kHelloTopic, instance_, h, kHelloPublishTimeoutS);
}

Status LearnerService::MaybeActivate() {
  std::string active;
  for (const auto& [key, p] : learners_)
    if (p.active) active = key;
  const double waited = MonotonicSeconds() - started_;
  if (role_ == Role::kProbing) {
    if (!active.empty()) {
      role_ = Role::kStandby;
      spdlog::info("learner: {} is active (epoch {}); standing by", active,
                   learners_[active].epoch);
      return PublishHello();
    }
    // A standby that follows an active learner not heard here: that one
    // may be gone unheard (a new reader does not hear a dead writer's
    // Hello), and the standby takes over when its lease ends.
    if (const std::string senior = Senior(true); !senior.empty()) {
      role_ = Role::kStandby;
      spdlog::info(
          "learner: {} follows an active learner (epoch {}) not heard here; "
          "standing by",
          senior, learners_[senior].follows);
      return PublishHello();
    }
    return waited < opt_.probe_s ? Status::Ok() : Activate();
  }
  if (!active.empty()) return Status::Ok();
  // The run is complete: it leaves when the learner that completed it has.
  if (!finished_by_.empty()) return Status::Ok();
  // With no active learner heard since it started, it waits
  // learner_timeout_s for one.
  const double now = MonotonicSeconds();
  if (!heard_active_ && now - standby_since_ < opt_.learner_timeout_s)
    return Status::Ok();
  // Of the standbys left, the one standing by the longest goes first; the
  // others wait for it to become active (or to go) for up to
  // learner_timeout_s more, from the active one's end or their own wait's.
  const double waiting_since =
      heard_active_ ? gone_at_ : standby_since_ + opt_.learner_timeout_s;
  if (now - waiting_since < opt_.learner_timeout_s && !Senior(false).empty())
    return Status::Ok();
  if (heard_active_)
    spdlog::warn("learner: the active learner is gone; taking over");
  else
    spdlog::warn("learner: no active learner heard in {:.1f} s; taking over",
                 opt_.learner_timeout_s);
  return Activate();
}

Status LearnerService::Activate() {
  const double t0 = MonotonicSeconds();
  GAMATR_RETURN_IF_ERROR(ClaimEpoch());
  // Heard at once as active, so a learner probing now stands by rather
  // than take over too while this one loads the checkpoint.
  role_ = Role::kActive;
  active_now_ = true;
  GAMATR_RETURN_IF_ERROR(PublishHello());
  // The sims it has heard, in the order of the slots they report, so each
  // keeps its place where it can.
  std::vector<std::pair<std::tuple<int, uint32_t, uint32_t>, std::string>>
      order;
  for (const auto& [key, info] : sims_) {
    const bool has = !info.reported.learner().empty();
    order.push_back(
        {{has ? 0 : 1, info.reported.worker(), info.reported.agent()}, key});
  }
  std::sort(order.begin(), order.end());
  groups_.clear();
  for (const auto& [rank, key] : order) Place(key, &sims_[key]);
  GAMATR_RETURN_IF_ERROR(Init());
  ++stats_.activations;
  ++activations_now_;
  stats_.epoch = epoch_;
  stats_.resumed_at = learner_->iteration();
  spdlog::info(
      "learner: active with epoch {} at iteration {}, {} sim(s) known "
      "({:.2f} s to resume)",
      epoch_, learner_->iteration(), sims_.size(), MonotonicSeconds() - t0);
  return PublishHello();
}

Status LearnerService::ClaimEpoch() {
  if (opt_.checkpoint.empty()) {
    epoch_ = std::max(epoch_, max_epoch_seen_) + 1;
    return Status::Ok();
  }
  return EpochFile(opt_.checkpoint + ".epoch")
      .Claim(std::max(epoch_, max_epoch_seen_), instance_, &epoch_);
}

Status LearnerService::Reclaim() {
  reclaim_ = false;
  const uint64_t was = epoch_;
  GAMATR_RETURN_IF_ERROR(ClaimEpoch());
  spdlog::warn(
      "learner: sims follow a learner of a greater epoch that is not heard; "
      "epoch {} -> {}",
      was, epoch_);
  stats_.epoch = epoch_;
  GAMATR_RETURN_IF_ERROR(PublishWeights());
  assign_dirty_ = true;
  return PublishHello();
}

Status LearnerService::StandDown(const std::string& why, bool heard) {
  spdlog::warn("learner: {}; standing down at iteration {} (epoch {})", why,
               learner_ ? learner_->iteration() : 0, epoch_);
  ++stats_.stand_downs;
  ++stand_downs_now_;
  role_ = Role::kStandby;
  active_now_ = false;
  // Superseded by one it hears: it takes over when that one is gone. Else
  // it waits for the other's Hello as a standby that has just started.
  heard_active_ = heard;
  standby_since_ = MonotonicSeconds();
  standby_wall_ = WallSeconds();
  fenced_ = false;
  reclaim_ = false;
  running_ = false;
  active_.clear();
  broken_.clear();
  groups_.clear();
  for (auto& [key, info] : sims_) {
    info.worker = info.agent = -1;
    info.confirmed = false;
  }
  assign_dirty_ = false;
  started_once_ = false;
  learner_.reset();
  journal_.reset();
  replayed_ = false;
  last_checkpoint_ = -1;
  failing_.clear();
  return PublishHello();
}

void LearnerService::OnSegment(const msg::TrajectorySegment& s) {
  if (role_ != Role::kActive) return;  // the active learner's traffic
  // Transit time of this run's segments (another run's on the same bus
  // is not ours to report).
  if (s.run() == opt_.run.run && s.send_time_ns() > 0) {
    latency_.Observe(std::max<int64_t>(0, WallNanos() - s.send_time_ns()) *
                     1e-9);
  }
  if (!running_ || s.start_id() != start_id_ || s.run() != opt_.run.run) {
    ++stats_.foreign_segments;
    return;
  }
  if (s.policy_version() != learner_->version()) {
    ++stats_.stale_segments;
    return;
  }
  auto it = active_.find(static_cast<int>(s.worker()));
  if (it == active_.end() || broken_.count(it->first)) return;
  Status st = it->second->Add(s);
  if (!st.ok()) {
    ++stats_.bad_segments;
    spdlog::warn("learner: segment of worker {} agent {} rejected: {}",
                 s.worker(), s.agent(), st.message());
  }
}

Status LearnerService::MaybeStart() {
  if (running_) return Status::Ok();
  std::vector<int> ready;
  for (const auto& [w, g] : groups_)
    if (Ready(g)) ready.push_back(w);
  if (ready.empty()) return Status::Ok();
  if (!started_once_ && static_cast<int>(ready.size()) < opt_.min_workers)
    return Status::Ok();
  started_once_ = true;
  running_ = true;
  start_id_ = RandomNonZeroId();
  start_time_ = MonotonicSeconds();
  last_progress_ = start_time_;
  active_.clear();
  broken_.clear();
  const int D = env::ObservationDim(params_);
  const int64_t it = learner_->iteration();
  const rl::RolloutWindow win = rl::WindowOf(
      it, rl::RolloutSteps(opt_.train, params_.T_max), params_.T_max);
  msg::Control c;
  c.set_run(opt_.run.run);
  c.set_kind(msg::Control::START_ITERATION);
  c.set_learner(instance_);
  c.set_epoch(epoch_);
  c.set_iteration(learner_->iteration());
  c.set_policy_version(learner_->version());
  c.set_start_id(start_id_);
  c.set_seed(opt_.run.seed);
  c.set_episode(win.episode);
  c.set_first_step(static_cast<uint32_t>(win.first_step));
  c.set_num_steps(static_cast<uint32_t>(win.steps));
  for (int w : ready) {
    c.add_workers(static_cast<uint32_t>(w));
    if (win.first_step != 0 && groups_[w].synced_through != it - 1)
      c.add_fresh_workers(static_cast<uint32_t>(w));
    active_[w] = std::make_unique<GroupAssembly>(
        win.steps, groups_[w].K, params_.M, params_.N, D, learner_->version(),
        params_.T_max);
  }
  std::string fresh;
  for (uint32_t w : c.fresh_workers())
    fresh += (fresh.empty() ? "; fresh worlds for worker " : ", ") +
             std::to_string(w);
  spdlog::info(
      "learner: iteration {} (policy version {}, episode {} steps {}-{}) on "
      "{} worker(s){}",
      it, learner_->version(), win.episode, win.first_step,
      win.first_step + win.steps - 1, ready.size(), fresh);
  return t_->Publish(bus::kControlTopic, opt_.run.run + "/start", c,
                     kControlPublishTimeoutS);
}

Status LearnerService::SaveCheckpoint() {
  if (opt_.checkpoint.empty()) return Status::Ok();
  Status s = WriteCheckpoint();
  if (fenced_) return Status::Ok();
  if (s.ok()) last_checkpoint_ = learner_->iteration();
  return OnWrite(metrics::kCheckpointFile, s);
}

Status LearnerService::WriteCheckpoint() {
  bool current = true;
  Status s =
      EpochFile(opt_.checkpoint + ".epoch")
          .IfCurrent(
              epoch_, instance_,
              [this] { return learner_->Save(opt_.checkpoint); }, &current);
  // Another learner has claimed the run: its checkpoint is not replaced.
  if (s.ok() && !current) fenced_ = true;
  return s;
}

Status LearnerService::OnWrite(const char* file, const Status& s) {
  int64_t& in_a_row = failing_[file];
  if (s.ok()) {
    if (in_a_row > 0)
      spdlog::info("learner: the {} is written again after {} failed writes",
                   file, in_a_row);
    in_a_row = 0;
    return s;
  }
  const bool checkpoint = std::string(file) == metrics::kCheckpointFile;
  ++(checkpoint ? stats_.checkpoint_write_failures
                : stats_.journal_write_failures);
  const std::string last = last_checkpoint_ < 0
                               ? "no checkpoint written yet"
                               : "the last good checkpoint is of iteration " +
                                     std::to_string(last_checkpoint_);
  if (opt_.stop_on_write_error)
    return Status::IoError(s.message() + "; " + last +
                           " (stopping: --write-errors stop)");
  if (in_a_row++ == 0)
    spdlog::error("learner: {}; {}; training goes on and tries again",
                  s.message(), last);
  return Status::Ok();
}

void LearnerService::DropSilentGroups() {
  for (const auto& [w, a] : active_) {
    if (!broken_.count(w) && !a->Complete()) {
      broken_.insert(w);
      // Its sims abandoned the window part-way or never ran it: their
      // worlds are not where the next window begins.
      groups_[w].synced_through = -1;
      ++stats_.discarded_groups;
      spdlog::warn(
          "learner: worker {} sent nothing for {} s; dropped from this "
          "iteration",
          w, opt_.iteration_timeout_s);
    }
  }
}

Status LearnerService::Finish() {
  if (!running_) return Status::Ok();
  bool all_done = true, any_data = false;
  for (const auto& [w, a] : active_) {
    if (broken_.count(w)) continue;
    if (!a->Complete())
      all_done = false;
    else
      any_data = true;
  }
  if (!all_done) {
    if (MonotonicSeconds() - last_progress_ > opt_.iteration_timeout_s)
      DropSilentGroups();
    return Status::Ok();
  }
  running_ = false;
  if (!any_data) {
    ++stats_.restarts;
    spdlog::warn(
        "learner: every started group broke; iteration {} starts again",
        learner_->iteration());
    return Status::Ok();
  }
  rl::RolloutBatch batch;
  int groups = 0;
  for (const auto& [w, a] : active_) {
    if (broken_.count(w)) continue;
    GAMATR_RETURN_IF_ERROR(batch.Append(a->batch()));
    groups_[w].synced_through = learner_->iteration();
    ++groups;
  }
  active_.clear();
  if (params_.system_reward()) rl::ApplySystemReward(params_.lambda, &batch);
  if (!opt_.dump_first_batch.empty() && !dumped_) {
    GAMATR_RETURN_IF_ERROR(rl::WriteBatchDump(batch, opt_.dump_first_batch));
    dumped_ = true;
  }
  if (!opt_.dump_batches.empty()) {
    GAMATR_RETURN_IF_ERROR(rl::WriteBatchDump(
        batch, rl::BatchDumpPath(opt_.dump_batches, learner_->iteration())));
  }
  const double collect_end = MonotonicSeconds();
  rl::UpdateStats us;
  if (opt_.no_update) {
    learner_->SkipUpdate();
  } else {
    GAMATR_RETURN_IF_ERROR(learner_->Update(batch, &us));
  }
  ++stats_.iterations_done;
  IterationReport r;
  r.iteration = learner_->iteration();
  r.version = learner_->version();
  r.groups = groups;
  r.sims = static_cast<int>(sims_.size());
  r.seconds = MonotonicSeconds() - start_time_;
  r.collect_seconds = collect_end - start_time_;
  r.env_steps = static_cast<int64_t>(batch.T) * batch.E;
  r.samples_per_s =
      static_cast<double>(batch.T) * batch.E * batch.M / r.seconds;
  r.mean_episode_reward = batch.MeanEpisodeReward();
  GAMATR_RETURN_IF_ERROR(PublishReport(r, us));
  if (on_iter_) GAMATR_RETURN_IF_ERROR(on_iter_(r));
  if (learner_->iteration() % opt_.checkpoint_every == 0)
    GAMATR_RETURN_IF_ERROR(SaveCheckpoint());
  if (!opt_.no_update) GAMATR_RETURN_IF_ERROR(PublishWeights());
  return Status::Ok();
}

Status LearnerService::PublishReport(const IterationReport& r,
                                     const rl::UpdateStats& us) {
  for (int m = 0; m < params_.M; ++m) {
    GAMATR_RETURN_IF_ERROR(
        PublishMetric(metrics::kMeanEpisodeReward, r.mean_episode_reward[m],
                      {{metrics::label::kUav, std::to_string(m + 1)}}));
  }
  GAMATR_RETURN_IF_ERROR(PublishMetric(metrics::kSamplesPerS, r.samples_per_s));
  GAMATR_RETURN_IF_ERROR(PublishMetric(
      metrics::kIterationEpisodes,
      static_cast<double>(r.env_steps) / static_cast<double>(params_.T_max)));
  GAMATR_RETURN_IF_ERROR(
      PublishMetric(metrics::kPolicyVersion, static_cast<double>(r.version)));
  GAMATR_RETURN_IF_ERROR(PublishMetric(metrics::kConnectedSims, r.sims));
  update_seconds_.Observe(r.seconds - r.collect_seconds);
  GAMATR_RETURN_IF_ERROR(
      PublishMetric(metrics::kUpdateSeconds, 0, {}, &update_seconds_));
  GAMATR_RETURN_IF_ERROR(
      PublishMetric(metrics::kTrajectoryLatencySeconds, 0, {}, &latency_));
  GAMATR_RETURN_IF_ERROR(PublishMetric(metrics::kCriticLoss, us.critic_loss));
  GAMATR_RETURN_IF_ERROR(PublishMetric(
      metrics::kDiscardedGroups, static_cast<double>(stats_.discarded_groups)));
  GAMATR_RETURN_IF_ERROR(PublishMetric(
      metrics::kStaleSegments, static_cast<double>(stats_.stale_segments)));
  for (const auto& [file, n] :
       {std::pair{metrics::kCheckpointFile, stats_.checkpoint_write_failures},
        std::pair{metrics::kJournalFile, stats_.journal_write_failures}}) {
    GAMATR_RETURN_IF_ERROR(PublishMetric(metrics::kWriteFailures,
                                         static_cast<double>(n),
                                         {{metrics::label::kFile, file}}));
  }
  for (const auto& [topic, rc] : t_->Rejected()) {
    for (const bus::RejectReason& r : bus::RejectReasons()) {
      GAMATR_RETURN_IF_ERROR(PublishMetric(
          metrics::kRejectedMessages, static_cast<double>(rc.of(r.reason)),
          {{metrics::label::kTopic, topic},
           {metrics::label::kReason, r.label}}));
    }
  }
  // Last: a monitor's receipt of it covers the whole iteration.
  return PublishMetric(metrics::kIterations, static_cast<double>(r.iteration));
}

void LearnerService::ExpireSilentSims() {
  const double now = MonotonicSeconds();
  std::vector<std::string> silent;
  for (const auto& [key, info] : sims_)
    if (now - info.last_seen > opt_.sim_timeout_s) silent.push_back(key);
  for (const auto& key : silent) {
    spdlog::warn("learner: sim {} sent no heartbeat for {} s", key,
                 opt_.sim_timeout_s);
    OnHello(key, nullptr);
  }
  silent.clear();
  for (const auto& [key, p] : learners_)
    if (now - p.last_seen > opt_.learner_timeout_s) silent.push_back(key);
  for (const auto& key : silent) {
    spdlog::warn("learner: learner {} sent no heartbeat for {} s", key,
                 opt_.learner_timeout_s);
    OnLearnerHello(key, nullptr);
  }
}

Status LearnerService::Run(const std::atomic<bool>& stop) {
  GAMATR_RETURN_IF_ERROR(opt_.Validate());
  GAMATR_RETURN_IF_ERROR(
      env::MakeParams(opt_.run.scenario, opt_.run.env, &params_));
  GAMATR_RETURN_IF_ERROR(run_dispatch_.Subscribe(t_));
  GAMATR_RETURN_IF_ERROR(t_->Advertise(bus::kHelloTopic));
  // Before anything is published: no sim is known yet, so none can be
  // taken as silent meanwhile (the Hellos wait in the reader).
  GAMATR_RETURN_IF_ERROR(WaitForRecorders());
  role_ = opt_.standby ? Role::kStandby : Role::kProbing;
  started_ = standby_since_ = MonotonicSeconds();
  standby_wall_ = WallSeconds();
  if (opt_.standby)
    spdlog::info("learner: {} standing by for run {} (checkpoint {})",
                 instance_, opt_.run.run, opt_.checkpoint);
  GAMATR_RETURN_IF_ERROR(PublishHello());
  bool done = false;
  while (!stop && !done) {
    std::vector<bus::Incoming> in;
    GAMATR_RETURN_IF_ERROR(t_->Receive(&in, 0.1));
    ExpireSilentSims();
    if (role_ == Role::kActive) GAMATR_RETURN_IF_ERROR(MaybeReplay());
    GAMATR_RETURN_IF_ERROR(run_dispatch_.Dispatch(&in));
    t_->Recycle(&in);  // the messages' storage for the next samples
    if (MonotonicSeconds() - last_hello_ >= bus::kHelloPeriodS)
      GAMATR_RETURN_IF_ERROR(PublishHello());
    if (role_ != Role::kActive) {
      if (finished_) {
        spdlog::info("learner: {} completed the run; leaving", finished_by_);
        return Status::Ok();
      }
      GAMATR_RETURN_IF_ERROR(MaybeActivate());
      continue;
    }
    GAMATR_RETURN_IF_ERROR(ActiveTurn(&done));
  }
  if (role_ != Role::kActive) return Status::Ok();  // stopped standing by
  return EndRun();
}

Status LearnerService::ActiveTurn(bool* done) {
  if (const std::string by = Superseder(); !by.empty()) {
    return StandDown("learner " + by + " is active with epoch " +
                         std::to_string(learners_[by].epoch) + " > " +
                         std::to_string(epoch_),
                     true);
  }
  if (learner_->iteration() >= opt_.iterations) {
    *done = true;
    return Status::Ok();
  }
  if (reclaim_) GAMATR_RETURN_IF_ERROR(Reclaim());
  if (assign_dirty_) {
    ReformGroups();
    GAMATR_RETURN_IF_ERROR(PublishAssign());
  }
  NoteFormedGroups();
  GAMATR_RETURN_IF_ERROR(Finish());
  if (fenced_) {
    return StandDown(
        "the epoch file names another learner (checkpoint not written)", false);
  }
  if (learner_->iteration() < opt_.iterations)
    GAMATR_RETURN_IF_ERROR(MaybeStart());
  metrics_reader_seen_ |= t_->Matched(bus::kMetricsTopic) > 0;
  return Status::Ok();
}

Status LearnerService::EndRun() {
  if (!opt_.checkpoint.empty()) {
    Status s = WriteCheckpoint();
    if (fenced_) {
      spdlog::warn(
          "learner: the epoch file names another learner; the final "
          "checkpoint is its to write");
    } else if (!s.ok()) {
      return Status::IoError(
          "the final checkpoint could not be written: " + s.message() +
          "; the last good checkpoint is " + "of iteration " +
          std::to_string(last_checkpoint_));
    } else {
      GAMATR_RETURN_IF_ERROR(OnWrite(metrics::kCheckpointFile, s));
    }
  }
  // Tells a standby the run is complete (or stopped: then it takes over).
  GAMATR_RETURN_IF_ERROR(PublishHello());
  return DrainMetrics();
}

Status LearnerService::DrainMetrics() {
  if (!metrics_reader_seen_ || opt_.metrics_drain_s <= 0) return Status::Ok();
  // The writer's history goes with this process: a monitor that is down
  // (restarting) is served it only while the learner is still here. The
  // monitor's Hello says what it has committed.
  const int64_t want = learner_->iteration();
  const double t0 = MonotonicSeconds();
  while (monitor_recorded_ < want) {
    if (MonotonicSeconds() - t0 > opt_.metrics_drain_s) {
      spdlog::warn(
          "learner: no monitor recorded iteration {} in {} s (it has {}); "
          "exiting",
          want, opt_.metrics_drain_s, monitor_recorded_);
      return Status::Ok();
    }
    std::vector<bus::Incoming> in;
    GAMATR_RETURN_IF_ERROR(t_->Receive(&in, 0.2));
    GAMATR_RETURN_IF_ERROR(drain_dispatch_.Dispatch(&in));
  }
  spdlog::info("learner: the monitor recorded iteration {} ({:.2f} s)", want,
               MonotonicSeconds() - t0);
  return Status::Ok();
}

}  // namespace gamatr::runtime
