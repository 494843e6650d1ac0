// The run config (msg::RunConfig, carried by every ASSIGN): what every
// process of a run agrees on. The learner makes it from the run's identity
// and its train options (runtime/learner_service.h FromTrainOptions); a sim
// reads it here into what it builds its envs and actor from.
// Thread safety: pure functions.
#ifndef GAMATR_RUNTIME_RUN_CONFIG_H_
#define GAMATR_RUNTIME_RUN_CONFIG_H_

#include <cstdint>
#include <map>
#include <string>

#include "common/status.h"
#include "env/params.h"
#include "gamatr.pb.h"
#include "rl/policy_net.h"

namespace gamatr::runtime {

// A run's identity, as the learner service is given it.
struct RunSpec {
  std::string run = "gamatr";
  std::string scenario = "paper-2x8";
  std::map<std::string, std::string> env;  // env overrides (env/params.h)
  uint64_t seed = 1;
  // Recorders to wait for before the first publications (msg::RunConfig
  // recorders), at most kMaxRecorders.
  int recorders = 0;
};
constexpr int kMaxRecorders = 64;

// A checked run config and what a sim builds from it.
struct RunSetup {
  msg::RunConfig config;
  env::EnvParams params;     // of config.scenario() with config.env()
  rl::PolicyNetOptions net;  // config.actor() over params' observation
};

// Checks every field of `c`; the error names it ("run_config.turn_groups:
// must be in [1, 65536]", "run_config.env: T_max: ...",
// "run_config: actor.actor_hidden: ...", "run_config.recorders: ...").
Status ReadRunConfig(const msg::RunConfig& c, RunSetup* out);

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_RUN_CONFIG_H_
