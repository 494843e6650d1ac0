#include "runtime/weights.h"

#include "bus/bus.h"
#include "common/fields.h"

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

void PutRunConfig(const RunConfig& c, msg::Control* m) {
  auto& cfg = *m->mutable_config();
  cfg["run"] = c.run;
  cfg["scenario"] = c.scenario;
  cfg["train.actor_hidden"] = std::to_string(c.actor_hidden);
  cfg["train.pair_shared"] = c.pair_shared ? "true" : "false";
  cfg["train.vel_pool"] = c.vel_pool ? "true" : "false";
  cfg["train.turn_groups"] = std::to_string(c.turn_groups);
  cfg["train.turn_group_min"] = std::to_string(c.turn_group_min);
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
      GAMATR_RETURN_IF_ERROR(
          ParseIntField("train.actor_hidden", v, &out.actor_hidden)
              .WithContext("control.config"));
    else if (k == "train.pair_shared")
      GAMATR_RETURN_IF_ERROR(
          ParseBoolField("train.pair_shared", v, &out.pair_shared)
              .WithContext("control.config"));
    else if (k == "train.vel_pool")
      GAMATR_RETURN_IF_ERROR(ParseBoolField("train.vel_pool", v, &out.vel_pool)
                                 .WithContext("control.config"));
    else if (k == "train.turn_groups")
      GAMATR_RETURN_IF_ERROR(
          ParseIntField("train.turn_groups", v, &out.turn_groups)
              .WithContext("control.config"));
    else if (k == "train.turn_group_min")
      GAMATR_RETURN_IF_ERROR(
          ParseIntField("train.turn_group_min", v, &out.turn_group_min)
              .WithContext("control.config"));
    else if (k == "seed")
      out.seed = std::strtoull(v.c_str(), nullptr, 10);
    else if (k.rfind("env.", 0) == 0)
      out.env[k.substr(4)] = v;
    else
      return Status::InvalidArgument("control.config: unknown key '" + k + "'");
  }
  if (out.turn_groups < 1 || out.turn_group_min < 1)
    return Status::InvalidArgument(
        "control.config: train.turn_groups and train.turn_group_min must be "
        ">= 1");
  if (out.actor_hidden < 1)
    return Status::InvalidArgument(
        "control.config: train.actor_hidden must be >= 1");
  GAMATR_RETURN_IF_ERROR(env::MakeParams(out.scenario, out.env, params)
                             .WithContext("control.config"));
  *c = out;
  return Status::Ok();
}

}  // namespace gamatr::runtime
