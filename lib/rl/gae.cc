#include "rl/gae.h"

namespace gamatr::rl {

GaeResult Gae(const torch::Tensor& rewards, const torch::Tensor& values,
              const torch::Tensor& next_values, const torch::Tensor& terminal,
              const torch::Tensor& episode_end, double gamma, double lambda) {
  torch::NoGradGuard no_grad;
  const int64_t T = rewards.size(0);
  torch::Tensor adv = torch::zeros_like(rewards);
  torch::Tensor delta =
      rewards + gamma * (1 - terminal.to(rewards.scalar_type())) * next_values -
      values;
  torch::Tensor carry_mask = 1 - episode_end.to(rewards.scalar_type());
  torch::Tensor next = torch::zeros_like(rewards[0]);
  for (int64_t t = T - 1; t >= 0; --t) {
    next = delta[t] + gamma * lambda * carry_mask[t] * next;
    adv[t] = next;
  }
  return {adv, adv + values};
}

ValueNormImpl::ValueNormImpl(int64_t dim, double beta, double eps)
    : beta_(beta), eps_(eps) {
  running_mean_ =
      register_buffer("running_mean", torch::zeros({dim}, torch::kFloat64));
  running_mean_sq_ =
      register_buffer("running_mean_sq", torch::zeros({dim}, torch::kFloat64));
  debias_ = register_buffer("debias", torch::zeros({1}, torch::kFloat64));
}

void ValueNormImpl::Update(const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  torch::Tensor flat = x.detach().to(torch::kFloat64).reshape({-1, x.size(-1)});
  torch::Tensor mean = flat.mean(0);
  torch::Tensor mean_sq = (flat * flat).mean(0);
  running_mean_.mul_(beta_).add_(mean * (1 - beta_));
  running_mean_sq_.mul_(beta_).add_(mean_sq * (1 - beta_));
  debias_.mul_(beta_).add_(1 - beta_);
}

torch::Tensor ValueNormImpl::Mean() const {
  return running_mean_ / debias_.clamp_min(eps_);
}

torch::Tensor ValueNormImpl::Var() const {
  torch::Tensor m = Mean();
  return (running_mean_sq_ / debias_.clamp_min(eps_) - m * m).clamp_min(1e-2);
}

torch::Tensor ValueNormImpl::Normalize(const torch::Tensor& x) const {
  return ((x.to(torch::kFloat64) - Mean()) / Var().sqrt()).to(x.scalar_type());
}

torch::Tensor ValueNormImpl::Denormalize(const torch::Tensor& x) const {
  return (x.to(torch::kFloat64) * Var().sqrt() + Mean()).to(x.scalar_type());
}

}  // namespace gamatr::rl
