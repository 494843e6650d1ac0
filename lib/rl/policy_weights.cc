#include "rl/policy_weights.h"

#include "common/paths.h"

namespace gamatr::rl {

void TensorsToMessage(const PolicyNet& net, msg::PolicyWeights* w) {
  w->clear_tensors();
  for (const auto& p : net.Parameters()) {
    auto* tp = w->add_tensors();
    tp->set_name(p.name);
    for (int64_t d : p.shape) tp->add_shape(d);
    tp->mutable_data()->Add(p.data, p.data + p.size);
  }
}

Status ApplyWeights(const msg::PolicyWeights& w, PolicyNet* net) {
  const std::vector<PolicyNet::ParamView> params = net->Parameters();
  if (static_cast<size_t>(w.tensors_size()) != params.size()) {
    return Status::InvalidArgument(
        "weights: " + std::to_string(w.tensors_size()) +
        " tensors, the actor has " + std::to_string(params.size()));
  }
  // Check everything before copying anything: a bad message leaves the net
  // as it was.
  std::vector<bool> seen(params.size(), false);
  for (const auto& t : w.tensors()) {
    size_t i = 0;
    while (i < params.size() && params[i].name != t.name()) ++i;
    if (i == params.size())
      return Status::InvalidArgument("weights: unknown tensor '" + t.name() +
                                     "'");
    if (seen[i])
      return Status::InvalidArgument("weights: tensor '" + t.name() +
                                     "' appears twice");
    seen[i] = true;
    std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
    if (shape != params[i].shape ||
        static_cast<size_t>(t.data_size()) != params[i].size) {
      return Status::InvalidArgument("weights: tensor '" + t.name() +
                                     "' has the wrong shape");
    }
  }
  for (const auto& t : w.tensors()) {
    std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
    GAMATR_RETURN_IF_ERROR(net->Set(t.name(), shape, t.data().data()));
  }
  return Status::Ok();
}

Status ReadPolicyFile(const std::string& path, msg::PolicyFile* out) {
  std::string bytes;
  if (!ReadFileToString(path, &bytes).ok())
    return Status::NotFound(path + ": cannot open the policy file");
  if (!out->ParseFromString(bytes))
    return Status::InvalidArgument(path + ": not a gamatr policy file");
  if (out->format() != kPolicyFileFormat) {
    return Status::InvalidArgument(
        path + ": format " + std::to_string(out->format()) +
        ", this build reads " + std::to_string(kPolicyFileFormat));
  }
  if (out->num_agents() < 1 ||
      static_cast<uint32_t>(out->agents_size()) != out->num_agents()) {
    return Status::InvalidArgument(
        path + ": agents: " + std::to_string(out->agents_size()) +
        " actors for num_agents " + std::to_string(out->num_agents()));
  }
  for (int m = 0; m < out->agents_size(); ++m) {
    if (out->agents(m).agent() != static_cast<uint32_t>(m) ||
        out->agents(m).tensors_size() == 0) {
      return Status::InvalidArgument(path + ": agents[" + std::to_string(m) +
                                     "]: missing or out of order");
    }
  }
  return Status::Ok();
}

}  // namespace gamatr::rl
