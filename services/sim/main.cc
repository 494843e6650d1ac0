// gamatr-sim: one UAV-BS agent of a rollout worker (runtime::SimWorker over
// DDS). Start any number; the learner groups them into workers.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>

#include "common/cli.h"
#include "common/instance.h"
#include "common/process.h"
#include "runtime/sim_worker.h"
#include "services/common_flags.h"

int main(int argc, char** argv) {
  // Log lines, errors included, go to stderr.
  spdlog::set_default_logger(spdlog::stderr_color_mt("gamatr-sim"));
  spdlog::set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-sim: one UAV-BS agent of a rollout worker"};
  gamatr::services::BusFlags bus_flags;
  bus_flags.Add(&app);
  gamatr::runtime::SimOptions opt;
  app.add_option("--envs", opt.num_envs, "environments stepped together (K)");
  app.add_option("--instance", opt.instance,
                 "instance id (default: host-pid-random)");
  app.add_option("--peer-timeout", opt.peer_timeout_s,
                 "seconds to wait for the group per step");
  app.add_option("--chunk-steps", opt.chunk_steps, "trajectory chunk length");
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  const std::atomic<bool>& stop = gamatr::services::InstallStopSignals();
  try {
    gamatr::Status s = opt.Validate();
    if (!s.ok()) {
      spdlog::error("gamatr-sim: {}", s.message());
      return 2;
    }
    // The readers carry the instance id: the group's members tell each
    // other's pairing readers from anyone else's (SimWorker::WaitForGroup).
    if (opt.instance.empty()) opt.instance = gamatr::MakeInstanceId("sim");
    gamatr::bus::BusOptions bus_options = bus_flags.Options();
    bus_options.endpoint_name = opt.instance;
    std::unique_ptr<gamatr::bus::DdsTransport> transport;
    s = gamatr::bus::DdsTransport::Open(bus_options, &transport);
    if (!s.ok()) {
      spdlog::error("gamatr-sim: {}", s.message());
      return s.code() == gamatr::Status::Code::kInvalidArgument ? 2 : 1;
    }
    gamatr::runtime::SimWorker sim(opt, transport.get());
    s = sim.Run(stop);
    std::string versions;
    for (int64_t v : sim.stats().applied_versions)
      versions += " " + std::to_string(v);
    spdlog::info(
        "gamatr-sim {}: {} episodes, {} abandoned, {} env-steps; applied "
        "versions:{}",
        sim.instance(), sim.stats().episodes, sim.stats().aborted,
        sim.stats().env_steps, versions);
    if (!s.ok()) {
      spdlog::error("gamatr-sim: {}", s.message());
      return 1;
    }
  } catch (const std::exception& e) {
    spdlog::error("gamatr-sim: {}", e.what());
    return 1;
  }
  return 0;
}
