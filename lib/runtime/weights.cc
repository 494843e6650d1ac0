#include "runtime/weights.h"

#include "bus/bus.h"

namespace gamatr::runtime {

msg::PolicyWeights ToWeightsMessage(
    const std::vector<std::pair<std::string, torch::Tensor>>& params,
    const std::string& run, int64_t version, int agent) {
  msg::PolicyWeights w;
  w.set_run(run);
  w.set_version(version);
  w.set_agent(static_cast<uint32_t>(agent));
  for (const auto& [name, t] : params) {
    auto* tp = w.add_tensors();
    tp->set_name(name);
    for (int64_t d : t.sizes()) tp->add_shape(d);
    torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
    tp->mutable_data()->Add(c.data_ptr<float>(),
                            c.data_ptr<float>() + c.numel());
  }
  w.set_checksum(bus::WeightsChecksum(w));
  return w;
}

Status ApplyWeights(const msg::PolicyWeights& w, rl::Actor& actor) {
  auto named = actor->named_parameters();
  if (static_cast<size_t>(w.tensors_size()) != named.size()) {
    return Status::InvalidArgument(
        "weights: " + std::to_string(w.tensors_size()) +
        " tensors, the actor has " + std::to_string(named.size()));
  }
  for (const auto& t : w.tensors()) {
    torch::Tensor* dst = named.find(t.name());
    if (!dst)
      return Status::InvalidArgument("weights: unknown tensor '" + t.name() +
                                     "'");
    std::vector<int64_t> shape(t.shape().begin(), t.shape().end());
    if (dst->sizes() != c10::IntArrayRef(shape)) {
      return Status::InvalidArgument("weights: tensor '" + t.name() +
                                     "' has the wrong shape");
    }
  }
  torch::NoGradGuard no_grad;
  for (const auto& t : w.tensors()) {
    torch::Tensor* dst = named.find(t.name());
    torch::Tensor src = torch::from_blob(const_cast<float*>(t.data().data()),
                                         dst->sizes(), torch::kFloat32);
    dst->copy_(src);
  }
  return Status::Ok();
}

void PutRunConfig(const RunConfig& c, msg::Control* m) {
  auto& cfg = *m->mutable_config();
  cfg["run"] = c.run;
  cfg["scenario"] = c.scenario;
  cfg["train.actor_hidden"] = std::to_string(c.actor_hidden);
  cfg["seed"] = std::to_string(c.seed);
  for (const auto& [k, v] : c.env) cfg["env." + k] = v;
}

Status GetRunConfig(const msg::Control& m, RunConfig* c,
                    env::EnvParams* params) {
  RunConfig out;
  for (const auto& [k, v] : m.config()) {
    if (k == "run")
      out.run = v;
    else if (k == "scenario")
      out.scenario = v;
    else if (k == "train.actor_hidden")
      out.actor_hidden = std::atoi(v.c_str());
    else if (k == "seed")
      out.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (k.rfind("env.", 0) == 0)
      out.env[k.substr(4)] = v;
    else
      return Status::InvalidArgument("control.config: unknown key '" + k + "'");
  }
  if (out.actor_hidden < 1)
    return Status::InvalidArgument(
        "control.config: train.actor_hidden must be >= 1");
  GAMATR_RETURN_IF_ERROR(env::MakeParams(out.scenario, out.env, params)
                             .WithContext("control.config"));
  *c = out;
  return Status::Ok();
}

}  // namespace gamatr::runtime
