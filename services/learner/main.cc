// gamatr-learner: the central learner (runtime::LearnerService over DDS).
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <atomic>
#include <cstdio>

#include "common/cli.h"
#include "common/paths.h"
#include "common/process.h"
#include "config/config.h"
#include "runtime/learner_service.h"
#include "runtime/progress.h"
#include "runtime/replay.h"
#include "services/common_flags.h"

namespace {

// The flags beyond the service's own options.
struct LearnerFlags {
  std::string scenario, algo, config_path, run = "gamatr", csv_path, replay;
  std::vector<std::string> sets;
  uint64_t seed = 1;
};

void AddFlags(CLI::App& app, LearnerFlags* f,
              gamatr::runtime::LearnerServiceOptions* opt) {
  app.add_option("--scenario", f->scenario, "preset (default paper-2x8)");
  app.add_option("--algo", f->algo,
                 "ippo, matr, hatrpo, graph-matr, attention-matr, ga-matr");
  app.add_option("--iterations", opt->iterations,
                 "stop after this many iterations");
  app.add_option("--seed", f->seed, "run seed");
  app.add_option("--run", f->run, "run name");
  app.add_option("--config", f->config_path,
                 "YAML config file (sections env, train)");
  app.add_option("--set", f->sets,
                 "override: KEY=VALUE (env) or train.KEY=VALUE");
  app.add_option("--checkpoint", opt->checkpoint,
                 "checkpoint file (resumed from if present)");
  app.add_option("--checkpoint-every", opt->checkpoint_every,
                 "iterations between checkpoints");
  app.add_option("--dump-first-batch", opt->dump_first_batch,
                 "write the first batch's obs and rewards");
  app.add_option("--dump-batches", opt->dump_batches,
                 "write every batch's obs and rewards to DIR/batch-<iter>.bin");
  app.add_option("--iteration-timeout", opt->iteration_timeout_s,
                 "drop a silent group after S seconds");
  app.add_option("--min-workers", opt->min_workers,
                 "complete worker groups to wait for before starting");
  opt->metrics_drain_s = 30;
  app.add_option("--metrics-drain", opt->metrics_drain_s,
                 "on completion wait up to S s for a monitor to record the "
                 "final iteration (default 30; 0: exit at once)");
  app.add_option_function<std::string>(
         "--write-errors",
         [opt](const std::string& v) {
           opt->stop_on_write_error = v == "stop";
         },
         "a checkpoint or metrics-journal write that fails (full or "
         "read-only disk): continue (default: log, count, keep the last good "
         "checkpoint, train on) or stop")
      ->check(CLI::IsMember({"continue", "stop"}));
  app.add_flag("--standby", opt->standby,
               "follow the active learner of the run and take over from its "
               "checkpoint (--checkpoint, shared) when it is gone");
  app.add_option("--probe", opt->probe_s,
                 "before becoming active, listen this long for an active "
                 "learner and stand by if there is one (default 1 s)");
  app.add_option("--learner-timeout", opt->learner_timeout_s,
                 "an active learner silent this long is taken as gone "
                 "(default 6 s; its lost liveliness is noticed within the "
                 "lease, --lease)");
  app.add_option("--recorders", opt->run.recorders,
                 "recorders (gamatr-bus record) the run waits for: the "
                 "learner and every sim hold their first publication on each "
                 "topic until this many recorders' readers have matched it, "
                 "so a recorder started before the run misses nothing "
                 "(default 0)");
  app.add_option("--recorder-wait", opt->recorder_wait_s,
                 "seconds the learner waits for them before it fails "
                 "(default 60)");
  app.add_flag("--no-update", opt->no_update,
               "collect only; the policy stays fixed (benchmarks)");
  app.add_option("--csv", f->csv_path,
                 "append one row per iteration to this CSV");
  app.add_option("--replay", f->replay,
                 "retrain from a bag (gamatr-bus record) without sims or "
                 "bus: the recorded run's config and seed, its windows in "
                 "order; each iteration's weights checked against the "
                 "recorded ones (--algo: another algorithm on the same "
                 "data, not checked; --iterations: stop after N)");
}

// The service's options from the config file and flags, checked (the
// error is the caller's input: exit 2).
gamatr::Status ResolveOptions(const CLI::App& app, const LearnerFlags& f,
                              gamatr::runtime::LearnerServiceOptions* opt) {
  gamatr::config::RunFlags rf;
  rf.config_path = f.config_path;
  rf.sets = f.sets;
  rf.scenario = f.scenario;
  rf.seed_given = app.count("--seed") > 0;
  rf.seed = f.seed;
  gamatr::config::ResolvedRun resolved;
  gamatr::Status s = gamatr::config::ResolveRun(rf, &resolved);
  gamatr::config::Config& cfg = resolved.config;
  opt->run.run = f.run;
  opt->run.seed = resolved.seed;
  opt->run.scenario = resolved.scenario;
  opt->run.env = cfg.sections["env"];
  if (s.ok())
    s = gamatr::rl::ApplyTrainOverrides(cfg.sections["train"], &opt->train);
  if (!f.algo.empty()) opt->train.algo = f.algo;
  if (s.ok()) s = opt->Validate();
  if (s.ok() && !opt->checkpoint.empty())
    s = gamatr::CheckWritableFile("--checkpoint", opt->checkpoint);
  if (s.ok() && !f.csv_path.empty())
    s = gamatr::CheckWritableFile("--csv", f.csv_path);
  return s;
}

int Fail(const gamatr::Status& s, int code) {
  std::fprintf(stderr, "gamatr-learner: error: %s\n", s.message().c_str());
  return code;
}

// Input errors (a bad option, a checkpoint of another run) exit 2.
int InputOr1(const gamatr::Status& s) {
  return s.code() == gamatr::Status::Code::kInvalidArgument ? 2 : 1;
}

int RunLearner(const gamatr::runtime::LearnerServiceOptions& opt,
               const gamatr::services::BusFlags& bus_flags,
               const std::string& csv_path, const std::atomic<bool>& stop) {
  torch::set_num_threads(opt.train.threads);
  std::unique_ptr<gamatr::bus::DdsTransport> transport;
  gamatr::Status s =
      gamatr::bus::DdsTransport::Open(bus_flags.Options(), &transport);
  if (!s.ok()) return Fail(s, InputOr1(s));
  gamatr::runtime::LearnerService service(opt, transport.get());
  std::unique_ptr<gamatr::runtime::ProgressLog> progress;
  s = gamatr::runtime::ProgressLog::Open(csv_path, opt.iterations, &progress);
  if (!s.ok()) return Fail(s, 1);
  service.set_on_iteration([&](const gamatr::runtime::IterationReport& r) {
    return progress->Record(r, stdout);
  });
  s = service.Run(stop);
  const auto& st = service.stats();
  std::printf(
      "learner: %lld iterations, %lld discarded groups, %lld stale segments, "
      "%lld restarts, %lld activations (epoch %llu), %lld stand-downs\n",
      static_cast<long long>(st.iterations_done),
      static_cast<long long>(st.discarded_groups),
      static_cast<long long>(st.stale_segments),
      static_cast<long long>(st.restarts),
      static_cast<long long>(st.activations),
      static_cast<unsigned long long>(st.epoch),
      static_cast<long long>(st.stand_downs));
  if (!opt.checkpoint.empty())
    std::printf("checkpoint: %s\n", opt.checkpoint.c_str());
  return s.ok() ? 0 : Fail(s, InputOr1(s));
}

// --replay: the bag's run retrained here; exits 1 if a checked iteration's
// weights differ from the recorded ones.
int RunReplay(const std::string& bag, const std::string& algo,
              int64_t iterations) {
  gamatr::runtime::ReplayOptions ro;
  ro.bag = bag;
  ro.algo = algo;
  ro.iterations = iterations;
  gamatr::runtime::ReplayResult r;
  int64_t first_diff = -1;
  const gamatr::Status s = gamatr::runtime::Replay(
      ro,
      [&](const gamatr::runtime::ReplayIteration& it) {
        if (it.verified && !it.identical && first_diff < 0)
          first_diff = it.iteration;
        std::printf(
            "replay: iter %lld version %lld groups %d update %.3f s "
            "weights %s\n",
            static_cast<long long>(it.iteration),
            static_cast<long long>(it.version), it.groups, it.update_seconds,
            !it.verified   ? "not checked"
            : it.identical ? "identical"
                           : "DIFFER");
      },
      &r);
  if (!s.ok())
    return Fail(s,
                s.code() == gamatr::Status::Code::kNotFound ? 2 : InputOr1(s));
  std::printf(
      "replay: %s on %s, seed %llu: %lld iterations, %lld checked, %lld "
      "identical to the recorded weights; %lld starts without a complete "
      "group, %lld late, %lld stale, %lld bad segments, %lld bad rows\n",
      r.algo.c_str(), r.scenario.c_str(),
      static_cast<unsigned long long>(r.seed),
      static_cast<long long>(r.iterations), static_cast<long long>(r.verified),
      static_cast<long long>(r.identical),
      static_cast<long long>(r.skipped_starts),
      static_cast<long long>(r.late_segments),
      static_cast<long long>(r.stale_segments),
      static_cast<long long>(r.bad_segments),
      static_cast<long long>(r.bad_rows));
  std::printf("replay: %.2f s for what took the live run %.2f s (%.2f x)\n",
              r.replay_seconds, r.live_seconds,
              r.live_seconds > 0 ? r.replay_seconds / r.live_seconds : 0.0);
  if (first_diff >= 0) {
    std::fprintf(stderr,
                 "gamatr-learner: error: replayed weights differ from the "
                 "recorded ones from iteration %lld on\n",
                 static_cast<long long>(first_diff));
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-learner: the central learner of a gamatr run"};
  gamatr::services::BusFlags bus_flags;
  bus_flags.Add(&app);
  LearnerFlags flags;
  gamatr::runtime::LearnerServiceOptions opt;
  AddFlags(app, &flags, &opt);
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  const std::atomic<bool>& stop = gamatr::services::InstallStopSignals();
  try {
    if (!flags.replay.empty())
      return RunReplay(flags.replay, flags.algo,
                       app.count("--iterations") ? opt.iterations : 0);
    const gamatr::Status s = ResolveOptions(app, flags, &opt);
    if (!s.ok()) return Fail(s, 2);
    return RunLearner(opt, bus_flags, flags.csv_path, stop);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-learner: error: %s\n", e.what());
    return 1;
  }
}
