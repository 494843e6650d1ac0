#include "rl/actor_jacobian.h"

#include <string>
#include <tuple>

namespace gamatr::rl {

namespace {

// A LayerNorm submodule's epsilon, by its name in the actor.
double NormEps(const Actor& actor, const std::string& name) {
  for (const auto& kv : actor->named_modules()) {
    if (kv.key() == name) {
      const auto* ln = kv.value()->as<torch::nn::LayerNormImpl>();
      TORCH_CHECK(ln != nullptr, "ActorJacobian: ", name,
                  " is not a LayerNorm");
      return ln->options.eps();
    }
  }
  TORCH_CHECK(false, "ActorJacobian: the actor has no module ", name);
  return 0;
}

}  // namespace

int ActorJacobian::Index(const std::string& name) const {
  for (size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return static_cast<int>(i);
  TORCH_CHECK(false, "ActorJacobian: the actor has no parameter ", name);
  return -1;
}

torch::Tensor ActorJacobian::Tangent(const torch::Tensor& v, int p) const {
  const torch::Tensor& x = params_[p].value;
  return v.narrow(0, params_[p].offset, x.numel()).view(x.sizes());
}

ActorJacobian::ActorJacobian(const Actor& actor, const torch::Tensor& obs) {
  torch::NoGradGuard no_grad;
  for (const auto& kv : actor->named_parameters()) {
    names_.push_back(kv.key());
    params_.push_back(Param{kv.value().detach(), num_params_});
    num_params_ += kv.value().numel();
  }
  const PolicyNetOptions& o = actor->options().net;
  rows_ = obs.size(0);
  auto value = [&](int p) -> const torch::Tensor& { return params_[p].value; };
  auto norm = [&](const torch::Tensor& x, const std::string& name,
                  LayerNormCache* c) {
    c->weight = Index(name + ".weight");
    c->bias = Index(name + ".bias");
    const auto r = torch::native_layer_norm(
        x, {x.size(1)}, value(c->weight), value(c->bias), NormEps(actor, name));
    c->rstd = std::get<2>(r);
    c->xhat = (x - std::get<1>(r)) * c->rstd;
    return std::get<0>(r);
  };
  torch::Tensor h = norm(obs, "in_norm", &in_norm_);
  for (size_t l = 0; l < o.hidden.size(); ++l) {
    BodyLayer b;
    const std::string lin = "body." + std::to_string(3 * l);
    b.weight = Index(lin + ".weight");
    b.bias = Index(lin + ".bias");
    b.input = h;
    const torch::Tensor z = torch::addmm(value(b.bias), h, value(b.weight).t());
    b.mask = (z > 0).to(z.scalar_type());
    h = norm(z * b.mask, "body." + std::to_string(3 * l + 2), &b.norm);
    body_.push_back(std::move(b));
  }
  features_ = h;
  auto head = [&](const std::string& name) {
    return HeadLinear{Index(name + ".weight"), Index(name + ".bias")};
  };
  vel_ = head("vel");
  pair_ = head("pair");
  power_ = head("power");
  bw_ = head("bw");
  log_std_ = Index("log_std");
  pair_gu_on_ = o.pair_shared;
  vel_pool_on_ = o.vel_pool;
  gu_set_on_ = o.gu_set > 0;
  if (pair_gu_on_ || vel_pool_on_ || gu_set_on_) {
    blocks_ = obs.narrow(1, o.gu_base, o.num_gus * o.gu_stride)
                  .reshape({rows_, o.num_gus, o.gu_stride});
  }
  if (pair_gu_on_) pair_gu_ = head("pair_gu");
  if (vel_pool_on_) {
    vel_pool_score_ = head("vel_pool_score");
    vel_pool_ = head("vel_pool");
    const torch::Tensor s =
        torch::matmul(blocks_, value(vel_pool_score_.weight).t()) +
        value(vel_pool_score_.bias);  // [B, N, 1]
    pool_weights_ = torch::softmax(s, 1);
    pool_mean_ = (pool_weights_ * blocks_).sum(1);  // [B, S]
  }
  if (gu_set_on_) {
    gu_set_ = head("gu_set");
    gu_set_out_ = head("gu_set_out");
    const torch::Tensor z = torch::matmul(blocks_, value(gu_set_.weight).t()) +
                            value(gu_set_.bias);  // [B, N, H]
    set_mask_ = (z > 0).to(z.scalar_type());
    set_mean_ = (z * set_mask_).mean(1);  // [B, H]
  }
}

torch::Tensor ActorJacobian::NormTangent(const LayerNormCache& c,
                                         const torch::Tensor& dx,
                                         const torch::Tensor& v) const {
  // y = g * xhat + b, xhat = (x - mean) * rstd:
  // dxhat = rstd * (dx - mean(dx) - xhat * mean(xhat * dx)).
  torch::Tensor dy =
      torch::addcmul(Tangent(v, c.bias), c.xhat, Tangent(v, c.weight));
  if (dx.defined()) {
    const torch::Tensor dxhat =
        (dx - dx.mean(1, true) - c.xhat * (c.xhat * dx).mean(1, true)) * c.rstd;
    dy.addcmul_(dxhat, params_[c.weight].value);
  }
  return dy;
}

torch::Tensor ActorJacobian::NormTranspose(
    const LayerNormCache& c, const torch::Tensor& g, bool need_input,
    std::vector<torch::Tensor>* grads) const {
  (*grads)[c.weight] = (g * c.xhat).sum(0);
  (*grads)[c.bias] = g.sum(0);
  if (!need_input) return torch::Tensor();
  const torch::Tensor gx = g * params_[c.weight].value;
  return (gx - gx.mean(1, true) - c.xhat * (gx * c.xhat).mean(1, true)) *
         c.rstd;
}

torch::Tensor ActorJacobian::LinearTangent(const HeadLinear& l,
                                           const torch::Tensor& x,
                                           const torch::Tensor& dx,
                                           const torch::Tensor& v) const {
  torch::Tensor out =
      torch::addmm(Tangent(v, l.bias), x, Tangent(v, l.weight).t());
  if (dx.defined()) out.addmm_(dx, params_[l.weight].value.t());
  return out;
}

void ActorJacobian::LinearTranspose(const HeadLinear& l, const torch::Tensor& x,
                                    const torch::Tensor& g,
                                    std::vector<torch::Tensor>* grads) const {
  (*grads)[l.weight] = torch::mm(g.t(), x);
  (*grads)[l.bias] = g.sum(0);
}

HeadOutputs ActorJacobian::Apply(const torch::Tensor& v) const {
  torch::NoGradGuard no_grad;
  TORCH_CHECK(v.dim() == 1 && v.size(0) == num_params_,
              "ActorJacobian::Apply: v must be [", num_params_, "]");
  torch::Tensor dh = NormTangent(in_norm_, torch::Tensor(), v);
  for (const BodyLayer& b : body_) {
    const torch::Tensor dz =
        LinearTangent(HeadLinear{b.weight, b.bias}, b.input, dh, v);
    dh = NormTangent(b.norm, dz * b.mask, v);
  }
  HeadOutputs out;
  out.vel_mean = LinearTangent(vel_, features_, dh, v);
  out.pair_logits = LinearTangent(pair_, features_, dh, v);
  out.power_logits = LinearTangent(power_, features_, dh, v);
  out.bw_logits = LinearTangent(bw_, features_, dh, v);
  out.vel_log_std = Tangent(v, log_std_).expand_as(out.vel_mean);
  if (pair_gu_on_) {
    out.pair_logits +=
        torch::matmul(blocks_, Tangent(v, pair_gu_.weight).t()).squeeze(-1) +
        Tangent(v, pair_gu_.bias);
  }
  if (vel_pool_on_) {
    const torch::Tensor ds =
        torch::matmul(blocks_, Tangent(v, vel_pool_score_.weight).t()) +
        Tangent(v, vel_pool_score_.bias);  // [B, N, 1]
    const torch::Tensor& a = pool_weights_;
    const torch::Tensor da = a * (ds - (a * ds).sum(1, true));
    const torch::Tensor dm = (da * blocks_).sum(1);  // [B, S]
    out.vel_mean += LinearTangent(vel_pool_, pool_mean_, dm, v);
  }
  if (gu_set_on_) {
    const torch::Tensor dz =
        torch::matmul(blocks_, Tangent(v, gu_set_.weight).t()) +
        Tangent(v, gu_set_.bias);                       // [B, N, H]
    const torch::Tensor df = (dz * set_mask_).mean(1);  // [B, H]
    const torch::Tensor dt = LinearTangent(gu_set_out_, set_mean_, df, v);
    const std::vector<torch::Tensor> t =
        dt.split_with_sizes({kVelDim, kNumOptions, kNumOptions}, 1);
    out.vel_mean += t[0];
    out.power_logits += t[1];
    out.bw_logits += t[2];
  }
  return out;
}

torch::Tensor ActorJacobian::Transpose(const HeadOutputs& u) const {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> grads(params_.size());
  const torch::Tensor& g_vel = u.vel_mean;
  const torch::Tensor& g_pair = u.pair_logits;
  grads[log_std_] = u.vel_log_std.sum(0);
  LinearTranspose(vel_, features_, g_vel, &grads);
  LinearTranspose(pair_, features_, g_pair, &grads);
  LinearTranspose(power_, features_, u.power_logits, &grads);
  LinearTranspose(bw_, features_, u.bw_logits, &grads);
  torch::Tensor g = torch::mm(g_vel, params_[vel_.weight].value);
  g.addmm_(g_pair, params_[pair_.weight].value);
  g.addmm_(u.power_logits, params_[power_.weight].value);
  g.addmm_(u.bw_logits, params_[bw_.weight].value);
  const int64_t S = blocks_.defined() ? blocks_.size(2) : 0;
  const torch::Tensor blocks2d =
      blocks_.defined() ? blocks_.reshape({-1, S}) : torch::Tensor();
  if (pair_gu_on_) {
    grads[pair_gu_.weight] = torch::mm(g_pair.reshape({1, -1}), blocks2d);
    grads[pair_gu_.bias] = g_pair.sum().reshape({1});
  }
  if (vel_pool_on_) {
    LinearTranspose(vel_pool_, pool_mean_, g_vel, &grads);
    const torch::Tensor g_m = torch::mm(g_vel, params_[vel_pool_.weight].value);
    const torch::Tensor g_a = torch::bmm(blocks_, g_m.unsqueeze(2));  // [B,N,1]
    const torch::Tensor& a = pool_weights_;
    const torch::Tensor g_s = a * (g_a - (a * g_a).sum(1, true));
    grads[vel_pool_score_.weight] = torch::mm(g_s.reshape({1, -1}), blocks2d);
    grads[vel_pool_score_.bias] = g_s.sum().reshape({1});
  }
  if (gu_set_on_) {
    const torch::Tensor g_t =
        torch::cat({g_vel, u.power_logits, u.bw_logits}, 1);
    LinearTranspose(gu_set_out_, set_mean_, g_t, &grads);
    const torch::Tensor g_f =
        torch::mm(g_t, params_[gu_set_out_.weight].value);  // [B, H]
    const int64_t N = blocks_.size(1), H = g_f.size(1);
    const torch::Tensor g_z =
        (set_mask_ * (g_f * (1.0 / static_cast<double>(N))).unsqueeze(1))
            .reshape({-1, H});  // [B * N, H]
    grads[gu_set_.weight] = torch::mm(g_z.t(), blocks2d);
    grads[gu_set_.bias] = g_z.sum(0);
  }
  for (size_t l = body_.size(); l-- > 0;) {
    const BodyLayer& b = body_[l];
    const torch::Tensor g_z = NormTranspose(b.norm, g, true, &grads) * b.mask;
    LinearTranspose(HeadLinear{b.weight, b.bias}, b.input, g_z, &grads);
    g = torch::mm(g_z, params_[b.weight].value);
  }
  NormTranspose(in_norm_, g, false, &grads);
  std::vector<torch::Tensor> flat;
  flat.reserve(grads.size());
  for (size_t i = 0; i < grads.size(); ++i) {
    flat.push_back(grads[i].defined()
                       ? grads[i].reshape({-1})
                       : torch::zeros({params_[i].value.numel()},
                                      params_[i].value.options()));
  }
  return torch::cat(flat);
}

}  // namespace gamatr::rl
