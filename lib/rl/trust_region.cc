#include "rl/trust_region.h"

#include <algorithm>
#include <cmath>
#include <utility>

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

namespace {
// Gradients w.r.t. params as one flat vector (zeros for unused params).
torch::Tensor Flatten(const std::vector<torch::Tensor>& grads,
                      const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> flat;
  for (size_t i = 0; i < params.size(); ++i) {
    flat.push_back(grads[i].defined() ? grads[i].reshape({-1})
                                      : torch::zeros({params[i].numel()},
                                                     params[i].options()));
  }
  return torch::cat(flat);
}
}  // namespace

torch::Tensor FlatGrad(const torch::Tensor& y,
                       const std::vector<torch::Tensor>& params,
                       bool create_graph, bool retain_graph) {
  return Flatten(torch::autograd::grad({y}, params, /*grad_outputs=*/{},
                                       retain_graph || create_graph,
                                       create_graph, /*allow_unused=*/true),
                 params);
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

GaussNewtonProduct::GaussNewtonProduct(ForwardFn forward,
                                       std::vector<torch::Tensor> params,
                                       OutputProduct h)
    : forward_(std::move(forward)),
      params_(std::move(params)),
      h_(std::move(h)) {
  outputs_ = forward_();
}

std::vector<torch::Tensor> GaussNewtonProduct::JacobianVector(
    const ForwardFn& forward, const std::vector<torch::Tensor>& params,
    const torch::Tensor& v) {
  // One forward pass carrying the tangent v on the parameters.
  std::vector<torch::Tensor> jv;
  torch::NoGradGuard no_grad;
  const uint64_t level = torch::autograd::forward_ad::enter_dual_level();
  int64_t off = 0;
  for (const auto& p : params) {
    const int64_t n = p.numel();
    p._set_fw_grad(v.narrow(0, off, n).view_as(p), level,
                   /*is_inplace_op=*/false);
    off += n;
  }
  for (const auto& out : forward()) {
    const torch::Tensor& t = out._fw_grad(level);
    jv.push_back(t.defined() ? t.clone() : torch::zeros_like(out));
  }
  torch::autograd::forward_ad::exit_dual_level(level);
  return jv;
}

torch::Tensor GaussNewtonProduct::operator()(const torch::Tensor& v) const {
  const std::vector<torch::Tensor> jv = JacobianVector(forward_, params_, v);
  // J^T (H J v): one backward pass through the graph built once.
  std::vector<torch::Tensor> w = h_(jv);
  return Flatten(torch::autograd::grad(outputs_, params_, w,
                                       /*retain_graph=*/true,
                                       /*create_graph=*/false,
                                       /*allow_unused=*/true),
                 params_);
}

TrustRegionResult TrustRegionStep(const TrustRegionProblem& pb,
                                  const TrustRegionOptions& o) {
  const std::vector<torch::Tensor>& params = pb.params;
  TrustRegionResult res;
  torch::Tensor old_flat = FlatParams(params);
  const SurrogateGradient sg = pb.gradient();
  const double old_loss = sg.value;
  const torch::Tensor& g = sg.grad;
  res.grad_norm = g.norm().item<double>();
  if (!(res.grad_norm > 0) || !std::isfinite(res.grad_norm)) return res;

  torch::Tensor full_step;
  {
    auto fvp = [&](const torch::Tensor& v) {
      return pb.fisher(v) + o.cg_damping * v;
    };
    torch::Tensor dir = ConjugateGradient(fvp, g, o.cg_iters);
    const double shs = pb.curvature
                           ? 0.5 * (pb.curvature(dir) +
                                    o.cg_damping * dir.dot(dir).item<double>())
                           : 0.5 * dir.dot(fvp(dir)).item<double>();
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
    const LineSearchPoint pt = pb.evaluate();
    res.backtracks = i + 1;
    res.kl = pt.kl;
    double improve;
    bool kl_ok;
    if (o.penalty) {
      improve = (pt.surrogate - o.penalty_c * pt.kl_max) - old_obj;
      kl_ok = true;
    } else {
      improve = pt.surrogate - old_loss;
      kl_ok = pt.kl <= o.kl_threshold;
    }
    res.improvement = improve;
    double exp_here = expected * frac;
    if (std::isfinite(pt.surrogate) && kl_ok && improve > 0 &&
        improve / exp_here >= o.accept_ratio) {
      res.accepted = true;
      return res;
    }
    double next = o.ls_coef;
    if (!o.penalty && o.ls_kl_rescale > 0 && !kl_ok && std::isfinite(pt.kl))
      next =
          std::min(next, o.ls_kl_rescale * std::sqrt(o.kl_threshold / pt.kl));
    frac *= next;
  }
  SetFlatParams(params, old_flat);
  return res;
}

TrustRegionResult TrustRegionStep(
    const std::vector<torch::Tensor>& params,
    const std::function<torch::Tensor()>& surrogate_fn,
    const std::function<torch::Tensor()>& kl_fn,
    const std::function<torch::Tensor()>& kl_max_fn,
    const TrustRegionOptions& o) {
  // The KL gradient graph is built once, reused by every product, and freed
  // with the problem.
  torch::Tensor kl_grad;
  TrustRegionProblem pb;
  pb.params = params;
  pb.gradient = [&] {
    torch::Tensor loss = surrogate_fn();
    return SurrogateGradient{loss.item<double>(), FlatGrad(loss, params)};
  };
  pb.evaluate = [&] {
    LineSearchPoint pt;
    pt.surrogate = surrogate_fn().item<double>();
    pt.kl = kl_fn().item<double>();
    pt.kl_max = o.penalty && kl_max_fn ? kl_max_fn().item<double>() : pt.kl;
    return pt;
  };
  pb.fisher = [&](const torch::Tensor& v) {
    if (!kl_grad.defined())
      kl_grad = FlatGrad(kl_fn(), params, /*create_graph=*/true);
    torch::Tensor gv = (kl_grad * v.detach()).sum();
    return FlatGrad(gv, params, false, /*retain_graph=*/true);
  };
  return TrustRegionStep(pb, o);
}

}  // namespace gamatr::rl
