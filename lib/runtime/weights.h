// Policy weights <-> PolicyWeights messages, and the run configuration
// carried by Control messages.
// Thread safety: pure functions (the actor argument is modified in place).
#ifndef GAMATR_RUNTIME_WEIGHTS_H_
#define GAMATR_RUNTIME_WEIGHTS_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "env/params.h"
#include "gamatr.pb.h"
#include "rl/actor.h"
#include "rl/options.h"

namespace gamatr::runtime {

msg::PolicyWeights ToWeightsMessage(
    const std::vector<std::pair<std::string, torch::Tensor>>& params,
    const std::string& run, int64_t version, int agent);

// Copies the message's tensors into the actor (names and shapes must match).
Status ApplyWeights(const msg::PolicyWeights& w, rl::Actor& actor);

// What every process of a run must agree on.
struct RunConfig {
  std::string run = "gamatr";
  std::string scenario = "paper-2x8";
  std::map<std::string, std::string> env;  // env overrides
  int actor_hidden = 128;
  uint64_t seed = 1;
};
void PutRunConfig(const RunConfig& c, msg::Control* m);
// Reads and validates; fills the env parameters too.
Status GetRunConfig(const msg::Control& m, RunConfig* c,
                    env::EnvParams* params);

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_WEIGHTS_H_
