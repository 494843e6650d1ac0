#include "rl/actor.h"

#include <cmath>

namespace gamatr::rl {

void InitLinear(torch::nn::Linear& layer, double gain) {
  torch::NoGradGuard no_grad;
  torch::nn::init::orthogonal_(layer->weight, gain);
  if (layer->bias.defined()) layer->bias.zero_();
}

ActorImpl::ActorImpl(const ActorOptions& o) : options_(o) {
  in_norm_ = register_module(
      "in_norm",
      torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.obs_dim})));
  body_ = register_module("body", torch::nn::Sequential());
  int64_t prev = o.obs_dim;
  for (int64_t h : o.hidden) {
    torch::nn::Linear lin(prev, h);
    InitLinear(lin, std::sqrt(2.0));
    body_->push_back(lin);
    body_->push_back(torch::nn::ReLU());
    body_->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
    prev = h;
  }
  vel_ = register_module("vel", torch::nn::Linear(prev, kVelDim));
  pair_ = register_module("pair", torch::nn::Linear(prev, o.num_gus));
  power_ = register_module("power", torch::nn::Linear(prev, kNumOptions));
  bw_ = register_module("bw", torch::nn::Linear(prev, kNumOptions));
  for (auto* l : {&vel_, &pair_, &power_, &bw_}) InitLinear(*l, o.output_gain);
  log_std_ =
      register_parameter("log_std", torch::full({kVelDim}, o.init_log_std));
}

Status CopyToPolicyNet(const Actor& actor, PolicyNet* net) {
  const ActorOptions& o = actor->options();
  const PolicyNetOptions& no = net->options();
  if (no.obs_dim != o.obs_dim || no.num_gus != o.num_gus ||
      no.hidden != o.hidden) {
    PolicyNetOptions want;
    want.obs_dim = o.obs_dim;
    want.num_gus = o.num_gus;
    want.hidden = o.hidden;
    *net = PolicyNet(want);
  }
  for (const auto& kv : actor->named_parameters()) {
    torch::Tensor t = kv.value().detach().to(torch::kFloat32).contiguous();
    std::vector<int64_t> shape(t.sizes().begin(), t.sizes().end());
    GAMATR_RETURN_IF_ERROR(net->Set(kv.key(), shape, t.data_ptr<float>()));
  }
  return Status::Ok();
}

HeadOutputs ActorImpl::forward(const torch::Tensor& obs) {
  torch::Tensor x = in_norm_(obs);
  x = body_->forward(x);
  HeadOutputs h;
  h.vel_mean = vel_(x);
  h.vel_log_std = log_std_.expand_as(h.vel_mean);
  h.pair_logits = pair_(x);
  h.power_logits = power_(x);
  h.bw_logits = bw_(x);
  return h;
}

}  // namespace gamatr::rl
