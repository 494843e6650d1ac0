#include "rl/actor.h"

#include <cmath>
#include <memory>

#include "env/channel.h"
#include "env/policies.h"

namespace gamatr::rl {

void InitLinear(torch::nn::Linear& layer, double gain) {
  torch::NoGradGuard no_grad;
  torch::nn::init::orthogonal_(layer->weight, gain);
  if (layer->bias.defined()) layer->bias.zero_();
}

ActorImpl::ActorImpl(const ActorOptions& options) : options_(options) {
  const PolicyNetOptions& o = options.net;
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
  const double gain = options.output_gain;
  for (auto* l : {&vel_, &pair_, &power_, &bw_}) InitLinear(*l, gain);
  std::unique_ptr<env::Policy> base;
  if (!o.residual.empty() && env::MakeResidualBase(o.residual, &base).ok()) {
    // Relative options: 0 is the base's; the actor's own: even.
    const int start = base->FliesGivenOptions()
                          ? static_cast<int>(env::AllocOption::kEven) - 1
                          : 0;
    const double q = options.residual_option_prob;
    torch::NoGradGuard no_grad;
    for (auto* l : {&power_, &bw_})
      (*l)->bias[start].fill_(std::log(3 * q / (1 - q)));
  }
  if (o.pair_shared) {
    pair_gu_ = register_module("pair_gu", torch::nn::Linear(o.gu_stride, 1));
    InitLinear(pair_gu_, gain);
  }
  if (o.vel_pool) {
    vel_pool_score_ =
        register_module("vel_pool_score", torch::nn::Linear(o.gu_stride, 1));
    vel_pool_ =
        register_module("vel_pool", torch::nn::Linear(o.gu_stride, kVelDim));
    InitLinear(vel_pool_score_, gain);
    InitLinear(vel_pool_, gain);
  }
  if (o.gu_set > 0) {
    gu_set_ =
        register_module("gu_set", torch::nn::Linear(o.gu_stride, o.gu_set));
    gu_set_out_ =
        register_module("gu_set_out", torch::nn::Linear(o.gu_set, kGuSetOut));
    InitLinear(gu_set_, std::sqrt(2.0));
    InitLinear(gu_set_out_, gain);
  }
  log_std_ = register_parameter("log_std",
                                torch::full({kVelDim}, options.init_log_std));
}

Status CopyToPolicyNet(const Actor& actor, PolicyNet* net) {
  const PolicyNetOptions& o = actor->options().net;
  if (!SameShape(net->options(), o)) {
    GAMATR_RETURN_IF_ERROR(o.Validate());
    *net = PolicyNet(o);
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
  torch::Tensor blocks;
  if (pair_gu_ || vel_pool_ || gu_set_) {
    // obs [..., D] -> GU blocks [..., N, S].
    const int64_t N = options_.net.num_gus, S = options_.net.gu_stride;
    std::vector<int64_t> shape(obs.sizes().begin(), obs.sizes().end() - 1);
    shape.push_back(N);
    shape.push_back(S);
    blocks = obs.narrow(-1, options_.net.gu_base, N * S).reshape(shape);
  }
  h.vel_mean = vel_(x);
  if (vel_pool_) {
    // Weights over the GUs [..., N, 1], the weighted mean block [..., S].
    torch::Tensor w = torch::softmax(vel_pool_score_(blocks), -2);
    h.vel_mean = h.vel_mean + vel_pool_((w * blocks).sum(-2));
  }
  h.vel_log_std = log_std_.expand_as(h.vel_mean);
  h.pair_logits = pair_(x);
  if (pair_gu_) {
    // One logit term per GU.
    h.pair_logits = h.pair_logits + pair_gu_(blocks).squeeze(-1);
  }
  h.power_logits = power_(x);
  h.bw_logits = bw_(x);
  if (gu_set_) {
    // mean_n ReLU(gu_set(block n)) [..., H] -> 3 + 4 + 4 terms.
    const torch::Tensor f = torch::relu(gu_set_(blocks)).mean(-2);
    const std::vector<torch::Tensor> t = gu_set_out_(f).split_with_sizes(
        {kVelDim, kNumOptions, kNumOptions}, -1);
    h.vel_mean = h.vel_mean + t[0];
    h.power_logits = h.power_logits + t[1];
    h.bw_logits = h.bw_logits + t[2];
  }
  return h;
}

}  // namespace gamatr::rl
