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

}  // namespace

Status Replay(const ReplayOptions& options,
              const std::function<void(const ReplayIteration&)>& on_iteration,
              ReplayResult* result) {
  GAMATR_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<bus::BagReader> bag;
  GAMATR_RETURN_IF_ERROR(bus::BagReader::Open(options.bag, &bag));
  RecordedRun rec;
  GAMATR_RETURN_IF_ERROR(ReadRecordedRun(*bag, &rec, &result->bad_rows));

  RunSetup setup;
  GAMATR_RETURN_IF_ERROR(
      ReadRunConfig(*rec.config, &setup).WithContext("replay: recorded"));
  const env::EnvParams& params = setup.params;
  rl::TrainOptions train;
  GAMATR_RETURN_IF_ERROR(rl::ApplyTrainOverrides(*rec.train, &train)
                             .WithContext("replay: recorded run_config"));
  const bool same_algo = options.algo.empty() || options.algo == train.algo;
  if (!options.algo.empty()) train.algo = options.algo;
  result->algo = train.algo;
  result->scenario = rec.config->scenario();
  result->seed = rec.config->seed();
  torch::set_num_threads(train.threads);
  std::unique_ptr<rl::Learner> learner;
  GAMATR_RETURN_IF_ERROR(
      rl::Learner::Create(train, params, rec.config->seed(), &learner));
  if (!train.imitate.empty())
    GAMATR_RETURN_IF_ERROR(
        rl::Imitate(params, rec.config->seed(), learner.get()));
  const int D = env::ObservationDim(params);
  const int M = params.M;

  // The checksums of `learner` now against the recorded ones.
  auto verify = [&](ReplayIteration* it) -> Status {
    GAMATR_RETURN_IF_ERROR(Checksums(*learner, rec.run, &it->replayed));
    it->version = learner->version();
    it->recorded.assign(M, 0);
    it->verified = same_algo;
    for (int m = 0; m < M; ++m) {
      auto w = rec.weights.find({learner->version(), static_cast<uint32_t>(m)});
      if (w == rec.weights.end()) {
        it->verified = false;
      } else {
        it->recorded[m] = w->second.checksum;
      }
    }
    it->identical = it->verified && it->recorded == it->replayed;
    return Status::Ok();
  };
  {
    // Version 0: the fresh learner's actors against the first weights.
    ReplayIteration first;
    GAMATR_RETURN_IF_ERROR(verify(&first));
    if (same_algo && first.verified && !first.identical)
      return Status::FailedPrecondition(
          "replay: the fresh learner's weights differ from the recorded "
          "version 0 (another build, or a run resumed from a checkpoint)");
  }

  std::optional<PendingStart> pending;
  std::map<uint64_t, bool> replayed_starts;
  int64_t first_start_ns = -1, last_weights_ns = 0;
  const double t0 = MonotonicSeconds();
  Status failed = Status::Ok();
  bool done = false;

  // Replays the pending start with the groups that delivered.
  auto finish = [&]() -> Status {
    if (!pending) return Status::Ok();
    PendingStart p = std::move(*pending);
    pending.reset();
    replayed_starts[p.control.start_id()] = true;
    rl::RolloutBatch batch;
    int groups = 0;
    for (const auto& [w, a] : p.groups) {
      if (!a->Complete()) continue;
      GAMATR_RETURN_IF_ERROR(batch.Append(a->batch()));
      ++groups;
    }
    if (groups == 0) {
      ++result->skipped_starts;
      return Status::Ok();
    }
    if (params.system_reward()) rl::ApplySystemReward(params.lambda, &batch);
    ReplayIteration it;
    const double u0 = MonotonicSeconds();
    rl::UpdateStats us;
    GAMATR_RETURN_IF_ERROR(learner->Update(batch, &us));
    it.update_seconds = MonotonicSeconds() - u0;
    it.iteration = learner->iteration();
    it.groups = groups;
    GAMATR_RETURN_IF_ERROR(verify(&it));
    ++result->iterations;
    if (it.verified) ++result->verified;
    if (it.identical) ++result->identical;
    for (int m = 0; m < M; ++m) {
      auto w = rec.weights.find({it.version, static_cast<uint32_t>(m)});
      if (w != rec.weights.end())
        last_weights_ns = std::max(last_weights_ns, w->second.recv_ns);
    }
    if (on_iteration) on_iteration(it);
    if (options.iterations > 0 && result->iterations >= options.iterations)
      done = true;
    return Status::Ok();
  };

  // Adds a segment of the pending start to its group; replays the start
  // once every group is complete.
  auto feed = [&](const msg::TrajectorySegment& s) -> Status {
    const msg::Control& c = pending->control;
    bool listed = false;
    for (uint32_t w : c.workers()) listed |= w == s.worker();
    if (!listed) return Status::Ok();
    if (s.policy_version() != learner->version()) {
      ++result->stale_segments;
      return Status::Ok();
    }
    auto& a = pending->groups[static_cast<int>(s.worker())];
    if (!a)
      a = std::make_unique<GroupAssembly>(
          static_cast<int>(c.num_steps()), static_cast<int>(s.num_envs()), M,
          params.N, D, learner->version(), params.T_max);
    if (!a->Add(s).ok()) ++result->bad_segments;
    return pending->Complete() ? finish() : Status::Ok();
  };
  // Segments recorded before their START_ITERATION (the recorder takes the
  // topics one after the other: a fast sim's segment can be taken before
  // the control that started it), by start id.
  std::map<uint64_t, std::vector<msg::TrajectorySegment>> early;

  bus::BagReadStats st;
  GAMATR_RETURN_IF_ERROR(bag->ForEach(
      {bus::kControlTopic, bus::kTrajectoryTopic},
      [&](const bus::BagMessage& m) {
        if (m.topic == bus::kControlTopic) {
          msg::Control c;
          if (!Parse(m, &c) || c.kind() != msg::Control::START_ITERATION ||
              c.run() != rec.run)
            return true;
          failed = finish();
          if (!failed.ok() || done) return false;
          if (first_start_ns < 0) first_start_ns = m.recv_ns;
          pending.emplace();
          pending->control = std::move(c);
          auto e = early.find(pending->control.start_id());
          if (e != early.end()) {
            std::vector<msg::TrajectorySegment> segs = std::move(e->second);
            early.erase(e);
            for (const auto& s : segs) {
              failed = feed(s);
              if (!failed.ok() || done) return false;
              if (!pending) break;
            }
          }
          return true;
        }
        msg::TrajectorySegment s;
        if (!Parse(m, &s) || s.run() != rec.run) return true;
        if (replayed_starts.count(s.start_id())) {
          ++result->late_segments;
          return true;
        }
        if (!pending || s.start_id() != pending->control.start_id()) {
          early[s.start_id()].push_back(std::move(s));
          return true;
        }
        failed = feed(s);
        return failed.ok() && !done;
      },
      &st));
  GAMATR_RETURN_IF_ERROR(failed);
  if (!done) GAMATR_RETURN_IF_ERROR(finish());
  result->bad_rows += st.bad_rows;
  result->replay_seconds = MonotonicSeconds() - t0;
  if (first_start_ns >= 0 && last_weights_ns > first_start_ns)
    result->live_seconds =
        static_cast<double>(last_weights_ns - first_start_ns) / 1e9;
  return Status::Ok();
}

}  // namespace gamatr::runtime
