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
#include "services/common_flags.h"

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-learner: the central learner of a gamatr run"};
  gamatr::services::BusFlags bus_flags;
  bus_flags.Add(&app);
  std::string scenario, algo, config_path, run = "gamatr";
  std::vector<std::string> sets;
  uint64_t seed = 1;
  gamatr::runtime::LearnerServiceOptions opt;
  app.add_option("--scenario", scenario, "preset (default paper-2x8)");
  app.add_option("--algo", algo,
                 "ippo, matr, hatrpo, graph-matr, attention-matr, ga-matr");
  app.add_option("--iterations", opt.iterations,
                 "stop after this many iterations");
  app.add_option("--seed", seed, "run seed");
  app.add_option("--run", run, "run name");
  app.add_option("--config", config_path,
                 "YAML config file (sections env, train)");
  app.add_option("--set", sets, "override: KEY=VALUE (env) or train.KEY=VALUE");
  app.add_option("--checkpoint", opt.checkpoint,
                 "checkpoint file (resumed from if present)");
  app.add_option("--checkpoint-every", opt.checkpoint_every,
                 "iterations between checkpoints");
  app.add_option("--dump-first-batch", opt.dump_first_batch,
                 "write the first batch's obs and rewards");
  app.add_option("--dump-batches", opt.dump_batches,
                 "write every batch's obs and rewards to DIR/batch-<iter>.bin");
  app.add_option("--iteration-timeout", opt.iteration_timeout_s,
                 "drop a silent group after S seconds");
  app.add_option("--min-workers", opt.min_workers,
                 "complete worker groups to wait for before starting");
  opt.metrics_drain_s = 30;
  app.add_option("--metrics-drain", opt.metrics_drain_s,
                 "on completion wait up to S s for a monitor to record the "
                 "final iteration (default 30; 0: exit at once)");
  app.add_flag("--no-update", opt.no_update,
               "collect only; the policy stays fixed (benchmarks)");
  std::string csv_path;
  app.add_option("--csv", csv_path, "append one row per iteration to this CSV");
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  const std::atomic<bool>& stop = gamatr::services::InstallStopSignals();
  try {
    gamatr::config::RunFlags rf;
    rf.config_path = config_path;
    rf.sets = sets;
    rf.scenario = scenario;
    rf.seed_given = app.count("--seed") > 0;
    rf.seed = seed;
    gamatr::config::ResolvedRun resolved;
    gamatr::Status s = gamatr::config::ResolveRun(rf, &resolved);
    gamatr::config::Config& cfg = resolved.config;
    opt.run.run = run;
    opt.run.seed = resolved.seed;
    opt.run.scenario = resolved.scenario;
    opt.run.env = cfg.sections["env"];
    if (s.ok())
      s = gamatr::rl::ApplyTrainOverrides(cfg.sections["train"], &opt.train);
    if (!algo.empty()) opt.train.algo = algo;
    if (s.ok()) s = opt.Validate();
    if (s.ok() && !opt.checkpoint.empty())
      s = gamatr::CheckWritableFile("--checkpoint", opt.checkpoint);
    if (s.ok() && !csv_path.empty())
      s = gamatr::CheckWritableFile("--csv", csv_path);
    if (!s.ok()) {
      std::fprintf(stderr, "gamatr-learner: error: %s\n", s.message().c_str());
      return 2;
    }
    torch::set_num_threads(opt.train.threads);
    std::unique_ptr<gamatr::bus::DdsTransport> transport;
    s = gamatr::bus::DdsTransport::Open(bus_flags.Options(), &transport);
    if (!s.ok()) {
      std::fprintf(stderr, "gamatr-learner: error: %s\n", s.message().c_str());
      return s.code() == gamatr::Status::Code::kInvalidArgument ? 2 : 1;
    }
    gamatr::runtime::LearnerService service(opt, transport.get());
    std::unique_ptr<gamatr::runtime::ProgressLog> progress;
    s = gamatr::runtime::ProgressLog::Open(csv_path, opt.iterations, &progress);
    if (!s.ok()) {
      std::fprintf(stderr, "gamatr-learner: error: %s\n", s.message().c_str());
      return 1;
    }
    service.set_on_iteration([&](const gamatr::runtime::IterationReport& r) {
      return progress->Record(r, stdout);
    });
    s = service.Run(stop);
    const auto& st = service.stats();
    std::printf(
        "learner: %lld iterations, %lld discarded groups, %lld stale segments, "
        "%lld restarts\n",
        static_cast<long long>(st.iterations_done),
        static_cast<long long>(st.discarded_groups),
        static_cast<long long>(st.stale_segments),
        static_cast<long long>(st.restarts));
    if (!opt.checkpoint.empty())
      std::printf("checkpoint: %s\n", opt.checkpoint.c_str());
    if (!s.ok()) {
      // A checkpoint of another run or a garbled one is the caller's input.
      std::fprintf(stderr, "gamatr-learner: error: %s\n", s.message().c_str());
      return s.code() == gamatr::Status::Code::kInvalidArgument ? 2 : 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-learner: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
