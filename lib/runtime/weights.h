// Policy weights <-> PolicyWeights messages, and the run configuration
// carried by Control messages.
// No LibTorch here: a sim acts through rl::PolicyNet.
// Thread safety: pure functions (the net argument is modified in place).
#ifndef GAMATR_RUNTIME_WEIGHTS_H_
#define GAMATR_RUNTIME_WEIGHTS_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "env/params.h"
#include "gamatr.pb.h"
#include "rl/policy.h"
#include "rl/policy_net.h"

namespace gamatr::runtime {

// One agent's policy as a message (the learner copies its actor into a
// PolicyNet first, rl/actor.h CopyToPolicyNet).
msg::PolicyWeights ToWeightsMessage(const rl::PolicyNet& net,
                                    const std::string& run, int64_t version,
                                    int agent);

// Copies the message's tensors into the net: every tensor of the net, once,
// with its shape; the error names the first that is not.
Status ApplyWeights(const msg::PolicyWeights& w, rl::PolicyNet* net);

// What every process of a run must agree on.
struct RunConfig {
  std::string run = "gamatr";
  std::string scenario = "paper-2x8";
  std::map<std::string, std::string> env;  // env overrides
  int actor_hidden = 128;
  bool pair_shared = false;  // train.pair_shared: the actor's shape
  bool vel_pool = false;     // train.vel_pool: the actor's shape
  int turn_groups = rl::kDefaultTurnGroups;  // train.turn_groups
  int turn_group_min = rl::kDefaultTurnGroupMin;
  uint64_t seed = 1;
};
void PutRunConfig(const RunConfig& c, msg::Control* m);
// Reads and validates; fills the env parameters too.
Status GetRunConfig(const msg::Control& m, RunConfig* c,
                    env::EnvParams* params);

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_WEIGHTS_H_
