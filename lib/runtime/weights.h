// Policy weights <-> PolicyWeights messages.
// No LibTorch here: a sim acts through rl::PolicyNet.
// Thread safety: pure functions (the net argument is modified in place).
#ifndef GAMATR_RUNTIME_WEIGHTS_H_
#define GAMATR_RUNTIME_WEIGHTS_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "gamatr.pb.h"
#include "rl/policy.h"
#include "rl/policy_net.h"
#include "rl/policy_weights.h"

namespace gamatr::runtime {

// One agent's policy as a message (the learner copies its actor into a
// PolicyNet first, rl/actor.h CopyToPolicyNet).
msg::PolicyWeights ToWeightsMessage(const rl::PolicyNet& net,
                                    const std::string& run, int64_t version,
                                    int agent);

// The message's tensors into the net (rl/policy_weights.h).
using rl::ApplyWeights;

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_WEIGHTS_H_
