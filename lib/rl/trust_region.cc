#include "rl/trust_region.h"

#include <cmath>

namespace gamatr::rl {

torch::Tensor ConjugateGradient(
    const std::function<torch::Tensor(const torch::Tensor&)>& Avp,
    const torch::Tensor& b, int iters, double residual_tol) {
  torch::Tensor x = torch::zeros_like(b);
  torch::Tensor r = b.clone();
  torch::Tensor p = b.clone();
  double rr = r.dot(r).item<double>();
  for (int i = 0; i < iters && rr > residual_tol; ++i) {
    torch::Tensor Ap = Avp(p);
    double alpha = rr / p.dot(Ap).item<double>();
    x += alpha * p;
    r -= alpha * Ap;
    double rr_new = r.dot(r).item<double>();
    p = r + (rr_new / rr) * p;
    rr = rr_new;
  }
  return x;
}

torch::Tensor FlatGrad(const torch::Tensor& y,
                       const std::vector<torch::Tensor>& params,
                       bool create_graph, bool retain_graph) {
  std::vector<torch::Tensor> grads =
      torch::autograd::grad({y}, params, /*grad_outputs=*/{},
                            retain_graph || create_graph, create_graph,
                            /*allow_unused=*/true);
  std::vector<torch::Tensor> flat;
  for (size_t i = 0; i < params.size(); ++i) {
    flat.push_back(grads[i].defined() ? grads[i].reshape({-1})
                                      : torch::zeros({params[i].numel()},
                                                     params[i].options()));
  }
  return torch::cat(flat);
}

torch::Tensor FlatParams(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> flat;
  for (const auto& p : params) flat.push_back(p.detach().reshape({-1}));
  return torch::cat(flat);
}

void SetFlatParams(const std::vector<torch::Tensor>& params,
                   const torch::Tensor& flat) {
  torch::NoGradGuard no_grad;
  int64_t off = 0;
  for (const auto& p : params) {
    int64_t n = p.numel();
    p.copy_(flat.narrow(0, off, n).view_as(p));
    off += n;
  }
}

torch::Tensor FisherVectorProduct(const std::function<torch::Tensor()>& kl_fn,
                                  const std::vector<torch::Tensor>& params,
                                  const torch::Tensor& v, double damping) {
  torch::Tensor kl = kl_fn();
  torch::Tensor g = FlatGrad(kl, params, /*create_graph=*/true);
  torch::Tensor gv = (g * v.detach()).sum();
  torch::Tensor hv = FlatGrad(gv, params);
  return hv + damping * v;
}

TrustRegionResult TrustRegionStep(
    const std::vector<torch::Tensor>& params,
    const std::function<torch::Tensor()>& surrogate_fn,
    const std::function<torch::Tensor()>& kl_fn,
    const std::function<torch::Tensor()>& kl_max_fn,
    const TrustRegionOptions& o) {
  TrustRegionResult res;
  torch::Tensor old_flat = FlatParams(params);
  torch::Tensor loss = surrogate_fn();
  const double old_loss = loss.item<double>();
  torch::Tensor g = FlatGrad(loss, params);
  res.grad_norm = g.norm().item<double>();
  if (!(res.grad_norm > 0) || !std::isfinite(res.grad_norm)) return res;

  torch::Tensor full_step;
  {
    // The KL gradient graph is built once, reused by every product, and
    // freed before the line search.
    torch::Tensor kl_grad = FlatGrad(kl_fn(), params, /*create_graph=*/true);
    auto fvp = [&](const torch::Tensor& v) {
      torch::Tensor gv = (kl_grad * v.detach()).sum();
      return FlatGrad(gv, params, false, /*retain_graph=*/true) +
             o.cg_damping * v;
    };
    torch::Tensor dir = ConjugateGradient(fvp, g, o.cg_iters);
    double shs = 0.5 * dir.dot(fvp(dir)).item<double>();
    if (!(shs > 0) || !std::isfinite(shs)) return res;
    // Quadratic model: 0.5 s^T F s = delta at s = step_size * dir.
    full_step = std::sqrt(o.kl_threshold / shs) * dir;
  }
  double expected = g.dot(full_step).item<double>();
  res.expected = expected;

  // In the penalty form the old objective is L(old) - C * KL_max(old, old)
  // = L(old).
  const double old_obj = old_loss;
  double frac = 1.0;
  for (int i = 0; i < o.ls_steps; ++i) {
    SetFlatParams(params, old_flat + frac * full_step);
    torch::NoGradGuard no_grad;
    double new_loss = surrogate_fn().item<double>();
    double kl = kl_fn().item<double>();
    res.backtracks = i + 1;
    res.kl = kl;
    double improve;
    bool kl_ok;
    if (o.penalty) {
      double kl_max = kl_max_fn ? kl_max_fn().item<double>() : kl;
      improve = (new_loss - o.penalty_c * kl_max) - old_obj;
      kl_ok = true;
    } else {
      improve = new_loss - old_loss;
      kl_ok = kl <= o.kl_threshold;
    }
    res.improvement = improve;
    double exp_here = expected * frac;
    if (std::isfinite(new_loss) && kl_ok && improve > 0 &&
        improve / exp_here >= o.accept_ratio) {
      res.accepted = true;
      return res;
    }
    frac *= o.ls_coef;
  }
  SetFlatParams(params, old_flat);
  return res;
}

}  // namespace gamatr::rl
