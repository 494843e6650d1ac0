// A PolicyNet's tensors <-> msg::PolicyWeights (the tensors only: the
// weights topic's run, version and checksum are runtime/weights.h's), and
// the policy file beside a checkpoint (<checkpoint>.policy): every agent's
// actor with its shape, readable without LibTorch (the Python binding's
// gamatr.load_policy).
// Thread safety: pure functions (the net argument is modified in place).
#ifndef GAMATR_RL_POLICY_WEIGHTS_H_
#define GAMATR_RL_POLICY_WEIGHTS_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "gamatr.pb.h"
#include "rl/policy_net.h"

namespace gamatr::rl {

// The net's tensors into w->tensors (replacing them).
void TensorsToMessage(const PolicyNet& net, msg::PolicyWeights* w);

// Copies the message's tensors into the net: every tensor of the net, once,
// with its shape; the error names the first that is not. A bad message
// leaves the net as it was.
Status ApplyWeights(const msg::PolicyWeights& w, PolicyNet* net);

// The version of msg::PolicyFile this build writes and reads.
constexpr uint32_t kPolicyFileFormat = 1;

// The policy file of a checkpoint path.
inline std::string PolicyFilePath(const std::string& checkpoint) {
  return checkpoint + ".policy";
}
// Reads and checks a policy file (every agent's tensors present; the error
// names the file and the field).
Status ReadPolicyFile(const std::string& path, msg::PolicyFile* out);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_POLICY_WEIGHTS_H_
