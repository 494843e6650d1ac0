#include "runtime/replay.h"

#include <torch/torch.h>

#include <map>
#include <memory>
#include <optional>

#include "bus/bag.h"
#include "bus/metrics.h"
#include "bus/topics.h"
#include "common/clock.h"
#include "env/env.h"
#include "gamatr.pb.h"
#include "rl/imitation.h"
#include "rl/learner.h"
#include "runtime/assembly.h"
#include "runtime/run_config.h"
#include "runtime/weights.h"

namespace gamatr::runtime {

namespace metrics = bus::metrics;

Status ReplayOptions::Validate() const {
  if (bag.empty()) return Status::InvalidArgument("replay: no bag given");
  if (iterations < 0)
    return Status::InvalidArgument("iterations: must be >= 0 (0: all)");
  if (!algo.empty()) {
    rl::AlgoSpec spec;
    GAMATR_RETURN_IF_ERROR(rl::LookupAlgo(algo, &spec).WithContext("algo"));
  }
  return Status::Ok();
}

namespace {

struct RecordedWeights {
  uint64_t checksum = 0;
  int64_t recv_ns = 0;
};

// What the first pass finds: the run's configuration and the live
// learner's weights per (version, agent).
struct RecordedRun {
  std::string run;
  std::optional<msg::RunConfig> config;
  std::optional<std::map<std::string, std::string>> train;  // without "train."
  std::string algo;
  std::map<std::pair<int64_t, uint32_t>, RecordedWeights> weights;
  int64_t first_iteration = -1;
};

template <typename T>
bool Parse(const bus::BagMessage& m, T* out) {
  return m.state == bus::InstanceState::kAlive &&
         m.schema == T::descriptor()->full_name() &&
         out->ParseFromString(m.payload);
}

Status ReadRecordedRun(bus::BagReader& bag, RecordedRun* r, int64_t* bad_rows) {
  bus::BagReadStats st;
  GAMATR_RETURN_IF_ERROR(bag.ForEach(
      {bus::kControlTopic, bus::kMetricsTopic, bus::kWeightsTopic},
      [&](const bus::BagMessage& m) {
        if (m.topic == bus::kControlTopic) {
          msg::Control c;
          if (!Parse(m, &c)) return true;
          if (c.kind() == msg::Control::ASSIGN && c.has_run_config() &&
              !r->config) {
            r->config = c.run_config();
            r->run = c.run();
          }
          if (c.kind() == msg::Control::START_ITERATION &&
              r->first_iteration < 0)
            r->first_iteration = c.iteration();
        } else if (m.topic == bus::kMetricsTopic) {
          msg::Metric x;
          if (!Parse(m, &x) || x.source() != metrics::kLearner ||
              x.name() != metrics::kRunConfig || r->train)
            return true;
          std::map<std::string, std::string> train;
          for (const auto& [k, v] : x.labels()) {
            if (k.rfind("train.", 0) == 0) train[k.substr(6)] = v;
            if (k == metrics::label::kAlgo) r->algo = v;
          }
          r->train = std::move(train);
        } else {
          msg::PolicyWeights w;
          if (!Parse(m, &w)) return true;
          r->weights.emplace(std::make_pair(w.version(), w.agent()),
                             RecordedWeights{w.checksum(), m.recv_ns});
        }
        return true;
      },
      &st));
  *bad_rows += st.bad_rows;
  if (!r->config)
    return Status::InvalidArgument(
        "replay: the bag has no ASSIGN control with a run config (record "
        "the control topic from the run's start)");
  if (!r->train)
    return Status::InvalidArgument(
        "replay: the bag has no run_config metric of the learner (record "
        "the metrics topic from the run's start)");
  if (r->first_iteration != 0)
    return Status::InvalidArgument(
        "replay: the bag's first START_ITERATION is iteration " +
        std::to_string(r->first_iteration) +
        " (replay needs the run from iteration 0)");
  return Status::Ok();
}

// The actors' checksums as the learner service would publish them.
Status Checksums(rl::Learner& learner, const std::string& run,
                 std::vector<uint64_t>* out) {
  out->clear();
  rl::PolicyNet net;
  for (int m = 0; m < learner.num_agents(); ++m) {
    GAMATR_RETURN_IF_ERROR(rl::CopyToPolicyNet(learner.actor(m), &net));
    out->push_back(ToWeightsMessage(net, run, learner.version(), m).checksum());
  }
  return Status::Ok();
}

// One start of the live run, with its groups' assemblies.
struct PendingStart {
  msg::Control control;
  std::map<int, std::unique_ptr<GroupAssembly>> groups;  // by worker
  bool Complete() const {
    if (groups.size() != static_cast<size_t>(control.workers_size()))
      return false;
    for (const auto& [w, a] : groups)
      if (!a->Complete()) return false;
    return true;
  }
};

using IterationFn = std::function<void(const ReplayIteration&)>;

// The recorded run's starts and segments, in the bag's order, fed to a
// fresh learner: each start is replayed once every group it listed has
// delivered (or when the next start comes, with the groups that did).
// Thread safety: one thread.
class Replayer {
 public:
  Replayer(const ReplayOptions& options, const RecordedRun& rec,
           const IterationFn& on_iteration, ReplayResult* result)
      : opt_(options), rec_(rec), on_iteration_(on_iteration), out_(result) {}

  // The learner of the recorded config (or options.algo); its version 0
  // checked against the recorded one.
  Status Init();
  // A recorded control row: a START_ITERATION of the run replays the
  // pending start and becomes the pending one.
  Status OnControl(msg::Control c, int64_t recv_ns);
  // A recorded trajectory row of the run.
  Status OnSegment(msg::TrajectorySegment s);
  // After the last row: the pending start, then the timing (the replay's
  // loop from `t0`, MonotonicSeconds).
  Status End(double t0);
  // options.iterations reached.
  bool done() const { return done_; }

 private:
  // The learner's checksums now against the recorded ones.
  Status Verify(ReplayIteration* it);
  // Replays the pending start with the groups that delivered.
  Status Finish();
  // Adds a segment of the pending start to its group; replays the start
  // once every group is complete.
  Status Feed(const msg::TrajectorySegment& s);

  const ReplayOptions& opt_;
  const RecordedRun& rec_;
  const IterationFn& on_iteration_;
  ReplayResult* out_;
  RunSetup setup_;
  bool same_algo_ = true;
  std::unique_ptr<rl::Learner> learner_;
  int D_ = 0, M_ = 0;
  std::optional<PendingStart> pending_;
  std::map<uint64_t, bool> replayed_starts_;
  // Segments recorded before their START_ITERATION (the recorder takes the
  // topics one after the other: a fast sim's segment can be taken before
  // the control that started it), by start id.
  std::map<uint64_t, std::vector<msg::TrajectorySegment>> early_;
  int64_t first_start_ns_ = -1, last_weights_ns_ = 0;
  bool done_ = false;
};

Status Replayer::Init() {
  GAMATR_RETURN_IF_ERROR(
      ReadRunConfig(*rec_.config, &setup_).WithContext("replay: recorded"));
  rl::TrainOptions train;
  GAMATR_RETURN_IF_ERROR(rl::ApplyTrainOverrides(*rec_.train, &train)
                             .WithContext("replay: recorded run_config"));
  same_algo_ = opt_.algo.empty() || opt_.algo == train.algo;
  if (!opt_.algo.empty()) train.algo = opt_.algo;
  out_->algo = train.algo;
  out_->scenario = rec_.config->scenario();
  out_->seed = rec_.config->seed();
  torch::set_num_threads(train.threads);
  const env::EnvParams& params = setup_.params;
  GAMATR_RETURN_IF_ERROR(
      rl::Learner::Create(train, params, rec_.config->seed(), &learner_));
  if (!train.imitate.empty())
    GAMATR_RETURN_IF_ERROR(
        rl::Imitate(params, rec_.config->seed(), learner_.get()));
  D_ = env::ObservationDim(params);
  M_ = params.M;
  ReplayIteration first;
  GAMATR_RETURN_IF_ERROR(Verify(&first));
  if (same_algo_ && first.verified && !first.identical)
    return Status::FailedPrecondition(
        "replay: the fresh learner's weights differ from the recorded "
        "version 0 (another build, or a run resumed from a checkpoint)");
  return Status::Ok();
}

Status Replayer::Verify(ReplayIteration* it) {
  GAMATR_RETURN_IF_ERROR(Checksums(*learner_, rec_.run, &it->replayed));
  it->version = learner_->version();
  it->recorded.assign(M_, 0);
  it->verified = same_algo_;
  for (int m = 0; m < M_; ++m) {
    auto w = rec_.weights.find({learner_->version(), static_cast<uint32_t>(m)});
    if (w == rec_.weights.end()) {
      it->verified = false;
    } else {
      it->recorded[m] = w->second.checksum;
    }
  }
  it->identical = it->verified && it->recorded == it->replayed;
  return Status::Ok();
}

Status Replayer::Finish() {
  if (!pending_) return Status::Ok();
  PendingStart p = std::move(*pending_);
  pending_.reset();
  replayed_starts_[p.control.start_id()] = true;
  rl::RolloutBatch batch;
  int groups = 0;
  for (const auto& [w, a] : p.groups) {
    if (!a->Complete()) continue;
    GAMATR_RETURN_IF_ERROR(batch.Append(a->batch()));
    ++groups;
  }
  if (groups == 0) {
    ++out_->skipped_starts;
    return Status::Ok();
  }
  const env::EnvParams& params = setup_.params;
  if (params.system_reward()) rl::ApplySystemReward(params.lambda, &batch);
  ReplayIteration it;
  const double u0 = MonotonicSeconds();
  rl::UpdateStats us;
  GAMATR_RETURN_IF_ERROR(learner_->Update(batch, &us));
  it.update_seconds = MonotonicSeconds() - u0;
  it.iteration = learner_->iteration();
  it.groups = groups;
  GAMATR_RETURN_IF_ERROR(Verify(&it));
  ++out_->iterations;
  if (it.verified) ++out_->verified;
  if (it.identical) ++out_->identical;
  for (int m = 0; m < M_; ++m) {
    auto w = rec_.weights.find({it.version, static_cast<uint32_t>(m)});
    if (w != rec_.weights.end())
      last_weights_ns_ = std::max(last_weights_ns_, w->second.recv_ns);
  }
  if (on_iteration_) on_iteration_(it);
  if (opt_.iterations > 0 && out_->iterations >= opt_.iterations) done_ = true;
  return Status::Ok();
}

Status Replayer::Feed(const msg::TrajectorySegment& s) {
  const msg::Control& c = pending_->control;
  bool listed = false;
  for (uint32_t w : c.workers()) listed |= w == s.worker();
  if (!listed) return Status::Ok();
  if (s.policy_version() != learner_->version()) {
    ++out_->stale_segments;
    return Status::Ok();
  }
  auto& a = pending_->groups[static_cast<int>(s.worker())];
  if (!a)
    a = std::make_unique<GroupAssembly>(
        static_cast<int>(c.num_steps()), static_cast<int>(s.num_envs()), M_,
        setup_.params.N, D_, learner_->version(), setup_.params.T_max);
  if (!a->Add(s).ok()) ++out_->bad_segments;
  return pending_->Complete() ? Finish() : Status::Ok();
}

Status Replayer::OnControl(msg::Control c, int64_t recv_ns) {
  if (c.kind() != msg::Control::START_ITERATION || c.run() != rec_.run)
    return Status::Ok();
  GAMATR_RETURN_IF_ERROR(Finish());
  if (done_) return Status::Ok();
  if (first_start_ns_ < 0) first_start_ns_ = recv_ns;
  pending_.emplace();
  pending_->control = std::move(c);
  auto e = early_.find(pending_->control.start_id());
  if (e == early_.end()) return Status::Ok();
  std::vector<msg::TrajectorySegment> segs = std::move(e->second);
  early_.erase(e);
  for (const auto& s : segs) {
    GAMATR_RETURN_IF_ERROR(Feed(s));
    if (done_ || !pending_) break;
  }
  return Status::Ok();
}

Status Replayer::OnSegment(msg::TrajectorySegment s) {
  if (s.run() != rec_.run) return Status::Ok();
  if (replayed_starts_.count(s.start_id())) {
    ++out_->late_segments;
    return Status::Ok();
  }
  if (!pending_ || s.start_id() != pending_->control.start_id()) {
    early_[s.start_id()].push_back(std::move(s));
    return Status::Ok();
  }
  return Feed(s);
}

Status Replayer::End(double t0) {
  if (!done_) GAMATR_RETURN_IF_ERROR(Finish());
  out_->replay_seconds = MonotonicSeconds() - t0;
  if (first_start_ns_ >= 0 && last_weights_ns_ > first_start_ns_)
    out_->live_seconds =
        static_cast<double>(last_weights_ns_ - first_start_ns_) / 1e9;
  return Status::Ok();
}

}  // namespace

Status Replay(const ReplayOptions& options, const IterationFn& on_iteration,
              ReplayResult* result) {
  GAMATR_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<bus::BagReader> bag;
  GAMATR_RETURN_IF_ERROR(bus::BagReader::Open(options.bag, &bag));
  RecordedRun rec;
  GAMATR_RETURN_IF_ERROR(ReadRecordedRun(*bag, &rec, &result->bad_rows));
  Replayer replayer(options, rec, on_iteration, result);
  GAMATR_RETURN_IF_ERROR(replayer.Init());
  const double t0 = MonotonicSeconds();
  Status failed = Status::Ok();
  bus::BagReadStats st;
  GAMATR_RETURN_IF_ERROR(bag->ForEach(
      {bus::kControlTopic, bus::kTrajectoryTopic},
      [&](const bus::BagMessage& m) {
        if (m.topic == bus::kControlTopic) {
          msg::Control c;
          if (Parse(m, &c))
            failed = replayer.OnControl(std::move(c), m.recv_ns);
        } else {
          msg::TrajectorySegment s;
          if (Parse(m, &s)) failed = replayer.OnSegment(std::move(s));
        }
        return failed.ok() && !replayer.done();
      },
      &st));
  GAMATR_RETURN_IF_ERROR(failed);
  result->bad_rows += st.bad_rows;
  return replayer.End(t0);
}

}  // namespace gamatr::runtime
