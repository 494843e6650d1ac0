#include "runtime/weights.h"

#include "bus/bus.h"

namespace gamatr::runtime {

msg::PolicyWeights ToWeightsMessage(const rl::PolicyNet& net,
                                    const std::string& run, int64_t version,
                                    int agent) {
  msg::PolicyWeights w;
  w.set_run(run);
  w.set_version(version);
  w.set_agent(static_cast<uint32_t>(agent));
  for (const auto& p : net.Parameters()) {
    auto* tp = w.add_tensors();
    tp->set_name(p.name);
    for (int64_t d : p.shape) tp->add_shape(d);
    tp->mutable_data()->Add(p.data, p.data + p.size);
  }
  w.set_checksum(bus::WeightsChecksum(w));
  return w;
}

Status ApplyWeights(const msg::PolicyWeights& w, rl::PolicyNet* net) {
  const std::vector<rl::PolicyNet::ParamView> params = net->Parameters();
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

}  // namespace gamatr::runtime
