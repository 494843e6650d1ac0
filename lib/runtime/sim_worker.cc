#include "runtime/sim_worker.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>

#include "bus/metrics.h"
#include "common/clock.h"
#include "common/instance.h"
#include "rl/policy.h"
#include "runtime/trajectory.h"

namespace gamatr::runtime {

namespace metrics = bus::metrics;

namespace {

// Whether the START `c` names worker group `worker`.
bool Names(const msg::Control& c, uint32_t worker) {
  for (uint32_t w : c.workers())
    if (w == worker) return true;
  return false;
}

// The worker group `assign` gives `instance`, or -1.
int64_t WorkerOf(const msg::Control& assign, const std::string& instance) {
  for (const auto& slot : assign.slots())
    if (slot.instance() == instance) return slot.worker();
  return -1;
}

// The instances `assign` places in worker group `worker`.
std::vector<std::string> MembersOf(const msg::Control& assign,
                                   uint32_t worker) {
  std::vector<std::string> members;
  for (const auto& slot : assign.slots())
    if (slot.worker() == worker) members.push_back(slot.instance());
  return members;
}

}  // namespace

Status SimOptions::Validate() const {
  if (num_envs < 1 || num_envs > static_cast<int>(kEnvIdsPerWorker))
    return Status::InvalidArgument("envs: must be in [1, 65536]");
  if (!(peer_timeout_s > 0))
    return Status::InvalidArgument("peer_timeout: must be > 0");
  if (chunk_steps < 1)
    return Status::InvalidArgument("chunk_steps: must be >= 1");
  if (instance.size() > 256)
    return Status::InvalidArgument("instance: at most 256 bytes (got " +
                                   std::to_string(instance.size()) + ")");
  if (!(metrics_drain_s >= 0) || metrics_drain_s > 3600)
    return Status::InvalidArgument("metrics_drain: must be in [0, 3600] s");
  return Status::Ok();
}

SimWorker::SimWorker(const SimOptions& o, bus::Transport* t) : opt_(o), t_(t) {
  if (opt_.instance.empty()) opt_.instance = MakeInstanceId("sim");
  // A gone instance (nullptr) changes nothing here: a learner's loss shows
  // as its next assignment, a peer's as its missing broadcasts.
  dispatch_
      .On<msg::Control>(bus::kControlTopic,
                        [this](const std::string&, msg::Control* c) {
                          return c ? OnControl(*c) : Status::Ok();
                        })
      .On<msg::PolicyWeights>(
          bus::kWeightsTopic,
          [this](const std::string&, msg::PolicyWeights* w) {
            return w ? OnWeights(w) : Status::Ok();
          })
      .On<msg::PairingBroadcast>(
          bus::kPairingTopic,
          [this](const std::string&, msg::PairingBroadcast* b) {
            return b ? OnPairing(b) : Status::Ok();
          });
}

Status SimWorker::PublishHello() {
  msg::Hello h;
  h.set_role("sim");
  h.set_instance(opt_.instance);
  h.set_pid(::getpid());
  h.set_host(HostName());
  h.mutable_sim()->set_num_envs(static_cast<uint32_t>(opt_.num_envs));
  if (assigned_) {
    h.mutable_slot()->set_learner(learner_);
    h.mutable_slot()->set_worker(worker_);
    h.mutable_slot()->set_agent(agent_);
    h.mutable_slot()->set_epoch(epoch_);
  }
  h.set_sequence(++hello_seq_);
  h.set_start_time(WallSeconds());
  last_hello_ = MonotonicSeconds();
  return t_->Publish(bus::kHelloTopic, opt_.instance, h);
}

Status SimWorker::Run(const std::atomic<bool>& stop) {
  GAMATR_RETURN_IF_ERROR(opt_.Validate());
  // A sim applies its own turns itself (ApplyDue skips them): its own
  // broadcasts need not come back to it.
  GAMATR_RETURN_IF_ERROR(t_->IgnoreOwn(bus::kPairingTopic));
  GAMATR_RETURN_IF_ERROR(dispatch_.Subscribe(t_));
  for (const char* topic :
       {bus::kPairingTopic, bus::kTrajectoryTopic, bus::kMetricsTopic}) {
    GAMATR_RETURN_IF_ERROR(t_->Advertise(topic));
  }
  GAMATR_RETURN_IF_ERROR(PublishHello());
  spdlog::info("sim {}: waiting for a slot (K={})", opt_.instance,
               opt_.num_envs);
  while (!stop) {
    GAMATR_RETURN_IF_ERROR(ReceiveAndDispatch(0.25));
    GAMATR_RETURN_IF_ERROR(TakePendingAssign());
    metrics_reader_seen_ |= t_->Matched(bus::kMetricsTopic) > 0;
    if (MonotonicSeconds() - last_hello_ > opt_.hello_every_s)
      GAMATR_RETURN_IF_ERROR(PublishHello());
    if (!have_start_ || !assigned_) continue;
    if (start_.start_id() == done_start_) continue;
    if (!WeightsFor(start_.policy_version())) continue;  // not yet arrived
    msg::Control start = start_;
    Status s = RunWindow(start, stop);
    done_start_ = start.start_id();
    cur_start_ = 0;
    inbox_.SetCurrent(0);
    inbox_.EraseStart(start.start_id());
    if (!s.ok()) {
      ++stats_.aborted;
      spdlog::warn("sim {}: window of iteration {} abandoned: {}",
                   opt_.instance, start.iteration(), s.message());
    }
    GAMATR_RETURN_IF_ERROR(TakePendingAssign());
  }
  if (metrics_reader_seen_ && opt_.metrics_drain_s > 0) {
    Status s = t_->Drain(bus::kMetricsTopic, opt_.metrics_drain_s);
    if (!s.ok())
      spdlog::warn("sim {}: metrics not acknowledged: {}", opt_.instance,
                   s.message());
  }
  return Status::Ok();
}

Status SimWorker::TakePendingAssign() {
  if (!assign_pending_ || cur_start_ != 0) return Status::Ok();
  const msg::Control assign = pending_assign_;
  GAMATR_RETURN_IF_ERROR(Configure(assign));  // keeps the START kept for it
  assign_pending_ = false;
  if (start_pending_ && assigned_ && pending_start_.learner() == learner_ &&
      Names(pending_start_, worker_)) {
    start_ = pending_start_;
    have_start_ = true;
  }
  start_pending_ = false;
  return Status::Ok();
}

bool SimWorker::Admit(uint64_t epoch, const std::string& learner) {
  if (learner == fence_learner_ && epoch == fence_epoch_) return true;
  if (!LearnerAfter(epoch, learner, fence_epoch_, fence_learner_)) {
    ++stats_.fenced;
    return false;
  }
  if (!fence_learner_.empty()) {
    spdlog::info("sim {}: learner {} (epoch {}) supersedes {} (epoch {})",
                 opt_.instance, learner, epoch, fence_learner_, fence_epoch_);
  }
  fence_epoch_ = epoch;
  fence_learner_ = learner;
  weights_.clear();  // an older learner's; its versions are not this one's
  return true;
}

Status SimWorker::OnControl(const msg::Control& c) {
  if (!Admit(c.epoch(), c.learner())) return Status::Ok();
  if (c.kind() == msg::Control::ASSIGN) return Configure(c);
  if (c.kind() == msg::Control::START_ITERATION && assigned_ &&
      c.learner() == learner_ && Names(c, worker_)) {
    start_ = c;
    have_start_ = true;
  }
  if (c.kind() == msg::Control::START_ITERATION && assign_pending_ &&
      c.learner() == pending_assign_.learner()) {
    const int64_t w = WorkerOf(pending_assign_, opt_.instance);
    if (w >= 0 && Names(c, static_cast<uint32_t>(w))) {
      pending_start_ = c;
      start_pending_ = true;
    }
  }
  if (c.kind() == msg::Control::STOP) {
    assigned_ = false;
    have_start_ = false;
  }
  return Status::Ok();
}

Status SimWorker::OnWeights(msg::PolicyWeights* w) {
  if (!Admit(w->epoch(), w->learner())) return Status::Ok();
  auto& by_version = weights_[w->agent()];
  by_version[w->version()] = std::move(*w);
  while (by_version.size() > 2) by_version.erase(by_version.begin());
  return Status::Ok();
}

Status SimWorker::OnPairing(msg::PairingBroadcast* b) {
  if (!assigned_ || b->worker() != worker_ || b->run() != cfg_.run() ||
      b->start_id() == 0) {
    return Status::Ok();
  }
  inbox_.Add(b);  // swaps b's contents in
  return Status::Ok();
}

Status SimWorker::Configure(const msg::Control& c) {
  for (const auto& slot : c.slots()) {
    if (slot.instance() != opt_.instance) continue;
    RunSetup setup;
    Status s =
        c.has_run_config()
            ? ReadRunConfig(c.run_config(), &setup)
            : Status::InvalidArgument("control: ASSIGN without run_config");
    if (!s.ok()) {
      spdlog::error("sim {}: bad run config from the learner: {}",
                    opt_.instance, s.message());
      return Status::Ok();  // keep running; a later assignment may be good
    }
    const msg::RunConfig& cfg = setup.config;
    const bool same = assigned_ && learner_ == c.learner() &&
                      worker_ == slot.worker() && agent_ == slot.agent() &&
                      cfg.run() == cfg_.run();
    // This assignment supersedes any deferred one (and the START kept for
    // it, unless both come from the same learner).
    if (!assign_pending_ || pending_assign_.learner() != c.learner())
      start_pending_ = false;
    assign_pending_ = false;
    if (same) {
      members_ = MembersOf(c, worker_);  // a partner may have been replaced
      return Status::Ok();
    }
    if (cur_start_ != 0) {
      // The window in progress holds references into env_ and net_:
      // abandon it (Pump sees the pending assignment) and take the slot
      // once it has unwound. A later assignment replaces this one.
      pending_assign_ = c;
      assign_pending_ = true;
      return Status::Ok();
    }
    learner_ = c.learner();
    epoch_ = c.epoch();
    worker_ = slot.worker();
    agent_ = slot.agent();
    members_ = MembersOf(c, worker_);
    cfg_ = cfg;
    params_ = setup.params;
    env::BatchEnv::Options eo;
    eo.params = setup.params;
    eo.seed = cfg.seed();
    eo.num_envs = opt_.num_envs;
    eo.first_env_id = FirstEnvId(worker_);
    GAMATR_RETURN_IF_ERROR(env::BatchEnv::Create(eo, &env_));
    net_ = rl::PolicyNet(setup.net);
    have_start_ = false;
    worlds_valid_ = false;  // new envs: a window that continues is refused
    assigned_ = true;
    ++stats_.assignments;
    stats_.last_applied_version = -1;
    spdlog::info("sim {}: slot worker {} agent {} (M={}, N={}, K={})",
                 opt_.instance, worker_, agent_, params_.M, params_.N,
                 opt_.num_envs);
    // The Hello tells the learner the slot is taken: it starts the group
    // only then.
    return PublishHello();
  }
  if (assigned_ && c.learner() != learner_) {
    // A new learner that has not placed us (yet): drop the old slot.
    assigned_ = false;
    have_start_ = false;
    assign_pending_ = false;
    return PublishHello();
  }
  assign_pending_ = false;  // superseded by this assignment
  return Status::Ok();
}

const msg::PolicyWeights* SimWorker::WeightsFor(int64_t version) const {
  auto a = weights_.find(agent_);
  if (a == weights_.end()) return nullptr;
  auto v = a->second.find(version);
  if (v == a->second.end() || v->second.run() != cfg_.run() ||
      v->second.learner() != learner_)
    return nullptr;
  return &v->second;
}

void SimWorker::ApplyDue(int t) {
  env::BatchEnv& env = *env_;
  for (int e = 0; e < env.num_envs(); ++e) {
    // An env already advanced past step t (AdvanceStep) takes nothing more.
    if (env.step(e) != t) continue;
    for (;;) {
      int next = env.NextAgent(e);
      if (next < 0 || next == static_cast<int>(agent_)) break;
      const msg::EnvPairing* pe = inbox_.Find(t, next, env.env_id(e));
      if (!pe) break;
      pairing_.assign(params_.N, 0);  // no allocation after the first
      std::vector<uint8_t>& pairing = pairing_;
      bool ok = true;
      for (uint32_t g : pe->gus()) {
        if (g >= static_cast<uint32_t>(params_.N))
          ok = false;
        else
          pairing[g] = 1;
      }
      double pos[3] = {pe->x(), pe->y(), pe->z()};
      Status s = ok ? env.ApplyBroadcast(e, next, pairing.data(), pos)
                    : Status::InvalidArgument("GU index out of range");
      if (!s.ok()) {
        spdlog::warn("sim {}: bad broadcast from agent {} dropped: {}",
                     opt_.instance, next, s.message());
        inbox_.Drop(t, next, env.env_id(e));
        break;
      }
    }
  }
}

void SimWorker::BeginEpisode(const msg::Control& start, bool from_step_zero) {
  const int K = env_->num_envs();
  episode_whole_ = from_step_zero;
  ep_reward_.assign(K, 0.0);
  ep_rate_.assign(K, 0.0);
  ep_std_.assign(K, 0.0);
  ep_served_.assign(K, 0.0);
  trace_.Clear();
  trace_.set_run(cfg_.run());
  trace_.set_worker(worker_);
  trace_.set_agent(agent_);
  trace_.set_iteration(start.iteration());
  trace_.set_env_id(env_->env_id(0));
  trace_.set_num_gus(static_cast<uint32_t>(params_.N));
}

Status SimWorker::BeginWindow(const msg::Control& start) {
  env::BatchEnv& env = *env_;
  const int K = env.num_envs();
  const uint32_t episode = start.episode();
  const int first = static_cast<int>(start.first_step());
  const int steps = start.num_steps() > 0 ? static_cast<int>(start.num_steps())
                                          : params_.T_max;
  win_.start = start;
  win_.first = first;
  win_.T = steps;
  win_.ends_episode = first + steps == params_.T_max;
  win_.chunk_begin = 0;
  if (first < 0 || first + steps > params_.T_max) {
    return Status::InvalidArgument("start: window [" + std::to_string(first) +
                                   ", " + std::to_string(first + steps) +
                                   ") outside the episode");
  }
  bool fresh = false;
  for (uint32_t w : start.fresh_workers()) fresh |= w == worker_;
  const bool valid = worlds_valid_;
  worlds_valid_ = false;  // until this window completes
  if (first == 0) {
    for (int e = 0; e < K; ++e) env.Reset(e, episode);
    BeginEpisode(start, true);
  } else if (fresh) {
    for (int e = 0; e < K; ++e)
      GAMATR_RETURN_IF_ERROR(env.ResetAt(e, episode, first));
    BeginEpisode(start, false);
  } else {
    for (int e = 0; e < K; ++e) {
      if (!valid || env.episode(e) != episode || env.step(e) != first) {
        return Status::FailedPrecondition(
            "worlds are not at step " + std::to_string(first) + " of episode " +
            std::to_string(episode) +
            "; the group must begin this window on fresh worlds");
      }
    }
  }
  return Status::Ok();
}

Status SimWorker::ApplyStartWeights(const msg::Control& start) {
  GAMATR_RETURN_IF_ERROR(
      ApplyWeights(*WeightsFor(start.policy_version()), &net_));
  stats_.last_applied_version = start.policy_version();
  if (stats_.applied_versions.empty() ||
      stats_.applied_versions.back() != start.policy_version()) {
    stats_.applied_versions.push_back(start.policy_version());
  }
  stats_.applied_epochs.push_back(start.epoch());
  return Status::Ok();
}

Status SimWorker::ReceiveAndDispatch(double timeout) {
  Status s = t_->Receive(&in_, timeout);
  if (s.ok()) s = dispatch_.Dispatch(&in_);
  t_->Recycle(&in_);  // the messages' storage for the next samples
  return s;
}

Status SimWorker::Pump(double timeout) {
  if (MonotonicSeconds() - last_hello_ > opt_.hello_every_s)
    GAMATR_RETURN_IF_ERROR(PublishHello());  // the heartbeat, mid-window too
  GAMATR_RETURN_IF_ERROR(ReceiveAndDispatch(timeout));
  if (!assigned_ || assign_pending_ || cur_start_ != win_.start.start_id()) {
    return Status::Unavailable("reassigned during the window");
  }
  if (have_start_ && start_.start_id() != win_.start.start_id()) {
    return Status::Unavailable("a new iteration started");
  }
  return Status::Ok();
}

Status SimWorker::WaitForGroup(const std::atomic<bool>& stop) {
  // Pairing broadcasts are volatile: every other sim of the group must have
  // matched before the first is sent (this one's own reader ignores its
  // writer). Readers are told apart by their endpoint names (the sims'
  // instance ids): a recorder's reader or another worker's sims do not
  // stand in for a member of this group.
  const double deadline = MonotonicSeconds() + opt_.peer_timeout_s;
  std::vector<std::string> others;
  for (const auto& m : members_)
    if (m != opt_.instance) others.push_back(m);
  const int want = static_cast<int>(others.size());
  while (t_->MatchedOf(bus::kPairingTopic, others) < want) {
    if (stop) return Status::Unavailable("stopping");
    if (MonotonicSeconds() > deadline)
      return Status::Timeout(
          "the group's pairing readers did not match: " +
          std::to_string(t_->MatchedOf(bus::kPairingTopic, others)) + " of " +
          std::to_string(want) + " members' readers");
    GAMATR_RETURN_IF_ERROR(Pump(0.05));
  }
  if (cfg_.recorders() == 0 || recorders_run_ == cfg_.run())
    return Status::Ok();
  const int n = static_cast<int>(cfg_.recorders());
  for (const char* topic : {bus::kPairingTopic, bus::kTrajectoryTopic,
                            bus::kMetricsTopic, bus::kTraceTopic}) {
    for (;;) {
      const Status s =
          t_->WaitForReaders(topic, bus::kRecorderEndpointPrefix, n, 0.05);
      if (s.ok()) break;
      if (s.code() != Status::Code::kTimeout) return s;
      if (stop) return Status::Unavailable("stopping");
      if (MonotonicSeconds() > deadline)
        return Status::Timeout("recorders: " + s.message() + " in " +
                               fmt::format("{:g}", opt_.peer_timeout_s) + " s");
      GAMATR_RETURN_IF_ERROR(Pump(0.05));
    }
  }
  recorders_run_ = cfg_.run();
  return Status::Ok();
}

Status SimWorker::WaitUntil(int t, const std::function<bool()>& ready,
                            const std::atomic<bool>& stop) {
  const double deadline = MonotonicSeconds() + opt_.peer_timeout_s;
  for (;;) {
    ApplyDue(t);
    if (ready()) return Status::Ok();
    if (stop) return Status::Unavailable("stopping");
    if (MonotonicSeconds() > deadline) {
      return Status::Timeout("no broadcast from the group for " +
                             std::to_string(opt_.peer_timeout_s) +
                             " s at step " + std::to_string(t));
    }
    GAMATR_RETURN_IF_ERROR(Pump(0.05));
  }
}

std::string SimWorker::Key() const {
  return cfg_.run() + "/" + std::to_string(worker_) + "/" +
         std::to_string(agent_);
}

Status SimWorker::Broadcast(int t, int k, const std::vector<int>& envs) {
  const env::BatchEnv& env = *env_;
  const int N = params_.N;
  msg::PairingBroadcast& b = bcast_;
  b.Clear();
  b.set_run(cfg_.run());
  b.set_worker(worker_);
  b.set_episode(win_.start.episode());
  b.set_step(static_cast<uint32_t>(t));
  b.set_agent(agent_);
  b.set_policy_version(win_.start.policy_version());
  b.set_start_id(win_.start.start_id());
  b.set_round(static_cast<uint32_t>(k));
  for (size_t i = 0; i < envs.size(); ++i) {
    const int e = envs[i];
    const uint8_t* pr = &turn_.result.pairing[i * N];
    auto* ep = b.add_envs();
    ep->set_env_id(env.env_id(e));
    ep->set_order_pos(static_cast<uint32_t>(k));
    for (int g = 0; g < N; ++g)
      if (pr[g]) ep->add_gus(static_cast<uint32_t>(g));
    const double* pos = env.UavPos(e, static_cast<int>(agent_));
    ep->set_x(pos[0]);
    ep->set_y(pos[1]);
    ep->set_z(pos[2]);
  }
  return t_->Publish(bus::kPairingTopic, Key(), b, opt_.peer_timeout_s);
}

Status SimWorker::TakeTurns(int row, const std::atomic<bool>& stop) {
  env::BatchEnv& env = *env_;
  const int K = env.num_envs(), me = static_cast<int>(agent_);
  const int t = win_.first + row;
  rl::TurnRecord rec;
  rec.batch = &chunk_;
  rec.t = row - win_.chunk_begin;
  rec.slot = 0;
  rec.actions = actions_.data();
  rec.stride = 1;
  for (int k = 0; k < params_.M; ++k) {
    envs_.clear();
    for (int e = 0; e < K; ++e)
      if (env.Order(e)[k] == me) envs_.push_back(e);
    if (envs_.empty()) continue;
    const int n = static_cast<int>(envs_.size());
    const int G =
        rl::TurnGroupCount(n, cfg_.turn_groups(), cfg_.turn_group_min());
    for (int g = 0; g < G; ++g) {
      rl::TurnGroup(envs_, g, G, &group_);
      GAMATR_RETURN_IF_ERROR(WaitUntil(
          t,
          [&] {
            for (int e : group_)
              if (env.NextAgent(e) != me) return false;
            return true;
          },
          stop));
      GAMATR_RETURN_IF_ERROR(
          rl::TakeTurn(net_, env, group_, me, cfg_.seed(), rec, &turn_));
      GAMATR_RETURN_IF_ERROR(Broadcast(t, k, group_));
    }
  }
  return Status::Ok();
}

Status SimWorker::AdvanceStep(int row, const std::atomic<bool>& stop) {
  env::BatchEnv& env = *env_;
  const int K = env.num_envs();
  const int t = win_.first + row;
  // Each env is advanced as soon as its last pairing is in, while the later
  // agents still act on the others (turns in groups). Envs are independent,
  // so the order of their advances changes nothing. An env is done with
  // this step once its step counter has passed t.
  Status failed;
  auto advance_ready = [&] {
    int left = 0;
    for (int e = 0; e < K && failed.ok(); ++e) {
      if (env.step(e) > t) continue;
      if (env.NextAgent(e) != -1) {
        ++left;
        continue;
      }
      failed = env.Advance(e, &actions_[e], 1);
      if (failed.ok()) RecordStep(row, e);
    }
    return left == 0 || !failed.ok();
  };
  GAMATR_RETURN_IF_ERROR(WaitUntil(t, advance_ready, stop));
  GAMATR_RETURN_IF_ERROR(failed);
  inbox_.DropBefore(t + 1);
  RecordTrace(t == 0, t + 1 == params_.T_max);
  stats_.env_steps += K;
  return Status::Ok();
}

void SimWorker::RecordStep(int row, int e) {
  const env::AgentStep& r = env_->LastStep(e, static_cast<int>(agent_));
  const size_t idx = chunk_.StepIndex(row - win_.chunk_begin, e, 0);
  chunk_.reward[idx] = static_cast<float>(r.reward);
  chunk_.mean_rate[idx] = static_cast<float>(r.mean_mbps);
  chunk_.std_rate[idx] = static_cast<float>(r.std_mbps);
  ep_reward_[e] += r.reward;
  ep_rate_[e] += r.mean_mbps;
  ep_std_[e] += r.std_mbps;
  ep_served_[e] += r.num_paired;
}

void SimWorker::RecordTrace(bool first_step, bool last_step) {
  const env::BatchEnv& env = *env_;
  const int N = params_.N, me = static_cast<int>(agent_);
  const double* u = env.UavPos(0, me);
  for (int i = 0; i < 3; ++i) trace_.add_uav_xyz(static_cast<float>(u[i]));
  for (int g = 0; g < N; ++g) {
    trace_.add_gu_xy(static_cast<float>(env.GuPos(0, g)[0]));
    trace_.add_gu_xy(static_cast<float>(env.GuPos(0, g)[1]));
  }
  const uint8_t* pr = env.LastPairing(0, me);
  std::string& steps = *trace_.mutable_pairing();
  for (int g = 0; g < N; ++g) steps.push_back(pr[g] ? 1 : 0);
  for (int g = 0; g < N; ++g) {
    if (!pr[g]) continue;
    if (first_step) trace_.add_pairing_start(static_cast<uint32_t>(g));
    if (last_step) trace_.add_pairing_end(static_cast<uint32_t>(g));
  }
}

Status SimWorker::FlushChunk(int row_end, bool final) {
  const env::BatchEnv& env = *env_;
  const int K = env.num_envs(), D = env.layout().dim;
  const int n = row_end - win_.chunk_begin;
  SegmentMeta meta;
  meta.run = cfg_.run();
  meta.worker = worker_;
  meta.agent = agent_;
  meta.policy_version = win_.start.policy_version();
  meta.iteration = win_.start.iteration();
  meta.episode = win_.start.episode();
  meta.start_id = win_.start.start_id();
  meta.step_begin = win_.chunk_begin;
  meta.final = final;
  meta.time_limit = final && win_.ends_episode;
  for (int e = 0; e < K; ++e) meta.env_ids.push_back(env.env_id(e));
  if (final) {
    for (int e = 0; e < K; ++e) {
      env.Observe(e, static_cast<int>(agent_),
                  &chunk_.obs[chunk_.StepIndex(n, e, 0) * D]);
    }
  }
  msg::TrajectorySegment s;
  EncodeSegment(meta, chunk_, n, &s);
  s.set_send_time_ns(WallNanos());
  win_.chunk_begin = row_end;
  return t_->Publish(bus::kTrajectoryTopic, Key(), s,
                     kTrajectoryPublishTimeoutS);
}

Status SimWorker::RunRows(const std::atomic<bool>& stop) {
  const int C = opt_.chunk_steps;
  for (int row = 0; row < win_.T; ++row) {
    const double t_row = MonotonicSeconds();
    GAMATR_RETURN_IF_ERROR(TakeTurns(row, stop));
    GAMATR_RETURN_IF_ERROR(AdvanceStep(row, stop));
    step_seconds_.Observe(MonotonicSeconds() - t_row);
    if (row + 1 == win_.T) {
      GAMATR_RETURN_IF_ERROR(FlushChunk(row + 1, true));
    } else if (row + 1 - win_.chunk_begin == C) {
      GAMATR_RETURN_IF_ERROR(FlushChunk(row + 1, false));
    }
  }
  return Status::Ok();
}

namespace {

// Agent me's position in the order of moves, the same in every env (the
// pipelined rows need a fixed order).
Status FixedOrderPosition(const env::BatchEnv& env, int me, int* k) {
  *k = env.OrderPosition(0, me);
  for (int e = 1; e < env.num_envs(); ++e) {
    if (env.OrderPosition(e, me) != *k) {
      return Status::Internal("fixed order: agent " + std::to_string(me) +
                              " at different positions across envs");
    }
  }
  return Status::Ok();
}

// The envs in G turn groups (rl::TurnGroup).
std::vector<std::vector<int>> TurnGroups(const std::vector<int>& envs, int G) {
  std::vector<std::vector<int>> groups(G);
  for (int g = 0; g < G; ++g) rl::TurnGroup(envs, g, G, &groups[g]);
  return groups;
}

}  // namespace

Status SimWorker::RunRowsPipelined(const std::atomic<bool>& stop) {
  env::BatchEnv& env = *env_;
  const int K = env.num_envs(), me = static_cast<int>(agent_);
  const int C = opt_.chunk_steps;
  int k = 0;
  GAMATR_RETURN_IF_ERROR(FixedOrderPosition(env, me, &k));
  envs_.resize(K);
  for (int e = 0; e < K; ++e) envs_[e] = e;
  const std::vector<std::vector<int>> groups = TurnGroups(
      envs_, rl::TurnGroupCount(K, cfg_.turn_groups(), cfg_.turn_group_min()));
  const int G = static_cast<int>(groups.size());
  std::vector<int> row(G, 0);        // each group's next window row
  std::vector<uint8_t> acted(G, 0);  // its turn of that row is taken
  rl::TurnRecord rec;
  rec.batch = &chunk_;
  rec.slot = 0;
  rec.actions = actions_.data();
  rec.stride = 1;
  int rows_done = 0;  // rows that every group has completed
  double t_row = MonotonicSeconds();
  double deadline = t_row + opt_.peer_timeout_s;
  auto all_next = [&](const std::vector<int>& group, int agent) {
    for (int e : group)
      if (env.NextAgent(e) != agent) return false;
    return true;
  };
  while (rows_done < win_.T) {
    const int chunk_end = std::min(win_.T, win_.chunk_begin + C);
    bool progressed = false;
    for (int g = 0; g < G; ++g) {
      if (row[g] >= chunk_end) continue;
      const int t = win_.first + row[g];
      ApplyDue(t);
      if (!acted[g] && all_next(groups[g], me)) {
        rec.t = row[g] - win_.chunk_begin;
        GAMATR_RETURN_IF_ERROR(
            rl::TakeTurn(net_, env, groups[g], me, cfg_.seed(), rec, &turn_));
        GAMATR_RETURN_IF_ERROR(Broadcast(t, k, groups[g]));
        acted[g] = 1;
        progressed = true;
      }
      if (acted[g] && all_next(groups[g], -1)) {
        for (int e : groups[g]) {
          GAMATR_RETURN_IF_ERROR(env.Advance(e, &actions_[e], 1));
          RecordStep(row[g], e);
        }
        if (g == 0) RecordTrace(t == 0, t + 1 == params_.T_max);
        stats_.env_steps += static_cast<int64_t>(groups[g].size());
        acted[g] = 0;
        ++row[g];
        progressed = true;
      }
    }
    const int least = *std::min_element(row.begin(), row.end());
    for (; rows_done < least; ++rows_done) {
      const double now = MonotonicSeconds();
      step_seconds_.Observe(now - t_row);
      t_row = now;
      inbox_.DropBefore(win_.first + rows_done + 1);
    }
    if (rows_done == chunk_end && chunk_end > win_.chunk_begin) {
      GAMATR_RETURN_IF_ERROR(FlushChunk(chunk_end, chunk_end == win_.T));
    }
    if (progressed) {
      deadline = MonotonicSeconds() + opt_.peer_timeout_s;
      continue;
    }
    if (stop) return Status::Unavailable("stopping");
    if (MonotonicSeconds() > deadline) {
      return Status::Timeout("no broadcast from the group for " +
                             std::to_string(opt_.peer_timeout_s) +
                             " s at step " +
                             std::to_string(win_.first + rows_done));
    }
    GAMATR_RETURN_IF_ERROR(Pump(0.05));
  }
  return Status::Ok();
}

Status SimWorker::RunWindow(const msg::Control& start,
                            const std::atomic<bool>& stop) {
  GAMATR_RETURN_IF_ERROR(ApplyStartWeights(start));
  cur_start_ = start.start_id();
  inbox_.SetCurrent(cur_start_);  // broadcasts that came before the START too
  GAMATR_RETURN_IF_ERROR(BeginWindow(start));
  GAMATR_RETURN_IF_ERROR(WaitForGroup(stop));
  const double t_begin = MonotonicSeconds();
  const int K = env_->num_envs(), C = opt_.chunk_steps;
  chunk_.Resize(C, K, 1, params_.N, env_->layout().dim);
  actions_.assign(K, env::AgentAction{});
  if (params_.random_order) {
    GAMATR_RETURN_IF_ERROR(RunRows(stop));
  } else {
    GAMATR_RETURN_IF_ERROR(RunRowsPipelined(stop));
  }
  cur_start_ = 0;
  inbox_.SetCurrent(0);
  inbox_.EraseStart(start.start_id());
  worlds_valid_ = true;
  ++stats_.windows;
  const double secs = MonotonicSeconds() - t_begin;
  GAMATR_RETURN_IF_ERROR(PublishMetric(start, metrics::kRolloutEnvStepsPerS,
                                       K * win_.T / secs, -1));
  GAMATR_RETURN_IF_ERROR(
      PublishMetric(start, metrics::kStepSeconds, 0, -1, &step_seconds_));
  GAMATR_RETURN_IF_ERROR(PublishRejected(start));
  if (win_.ends_episode) {
    ++stats_.episodes;
    GAMATR_RETURN_IF_ERROR(PublishEpisode(start));
  }
  return Status::Ok();
}

Status SimWorker::PublishMetric(const msg::Control& start,
                                const std::string& name, double value, int e,
                                bus::metrics::Histogram* hist) {
  const std::string source = metrics::SimSource(worker_, agent_);
  msg::Metric m;
  m.set_source(source);
  m.set_name(name);
  m.set_step(start.iteration());
  m.set_wall_time(WallSeconds());
  m.set_value(value);
  if (hist) hist->Fill(&m);
  auto& lb = *m.mutable_labels();
  lb[metrics::label::kRun] = cfg_.run();
  lb[metrics::label::kWorker] = std::to_string(worker_);
  lb[metrics::label::kUav] = std::to_string(agent_ + 1);
  lb[metrics::label::kPolicyVersion] = std::to_string(start.policy_version());
  std::string key = source + "/" + name;
  if (e >= 0) {
    lb[metrics::label::kEnv] = std::to_string(env_->env_id(e));
    key += "/" + std::to_string(e);
  }
  return t_->Publish(bus::kMetricsTopic, key, m, kMetricPublishTimeoutS);
}

Status SimWorker::PublishRejected(const msg::Control& start) {
  for (const auto& [topic, rc] : t_->Rejected()) {
    for (const bus::RejectReason& r : bus::RejectReasons()) {
      const uint64_t n = rc.of(r.reason);
      uint64_t& sent = rejected_sent_[topic + "/" + r.label];
      if (n == sent) continue;
      sent = n;
      const std::string source = metrics::SimSource(worker_, agent_);
      msg::Metric m;
      m.set_source(source);
      m.set_name(metrics::kRejectedMessages);
      m.set_step(start.iteration());
      m.set_wall_time(WallSeconds());
      m.set_value(static_cast<double>(n));
      auto& lb = *m.mutable_labels();
      lb[metrics::label::kRun] = cfg_.run();
      lb[metrics::label::kWorker] = std::to_string(worker_);
      lb[metrics::label::kUav] = std::to_string(agent_ + 1);
      lb[metrics::label::kTopic] = topic;
      lb[metrics::label::kReason] = r.label;
      GAMATR_RETURN_IF_ERROR(t_->Publish(bus::kMetricsTopic,
                                         source + "/" +
                                             metrics::kRejectedMessages + "/" +
                                             topic + "/" + r.label,
                                         m, kMetricPublishTimeoutS));
    }
  }
  return Status::Ok();
}

Status SimWorker::PublishEpisode(const msg::Control& start) {
  // An episode this sim joined mid-way (fresh worlds) is not a whole
  // episode: no episode metrics, no trace.
  if (!episode_whole_) return Status::Ok();
  const double T = params_.T_max;
  // With the system reward a sim sees only its own GUs: it reports its own
  // (paper) objective under another name; the learner reports the system
  // reward (mean_episode_reward).
  const char* reward_name = params_.system_reward() ? metrics::kOwnEpisodeReward
                                                    : metrics::kEpisodeReward;
  for (int e = 0; e < env_->num_envs(); ++e) {
    GAMATR_RETURN_IF_ERROR(PublishMetric(start, reward_name, ep_reward_[e], e));
    GAMATR_RETURN_IF_ERROR(
        PublishMetric(start, metrics::kMeanRateMbps, ep_rate_[e] / T, e));
    GAMATR_RETURN_IF_ERROR(
        PublishMetric(start, metrics::kFairnessStdMbps, ep_std_[e] / T, e));
    GAMATR_RETURN_IF_ERROR(
        PublishMetric(start, metrics::kGusServed, ep_served_[e] / T, e));
  }
  trace_.set_episode_reward(ep_reward_[0]);
  return t_->Publish(bus::kTraceTopic, Key(), trace_, kTracePublishTimeoutS);
}

}  // namespace gamatr::runtime
