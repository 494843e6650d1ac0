#include "rl/heads.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace gamatr::rl {

HeadOutputs HeadOutputs::Cat(const std::vector<HeadOutputs>& parts) {
  std::vector<std::vector<torch::Tensor>> columns(5);
  for (const HeadOutputs& h : parts) {
    const std::vector<torch::Tensor> l = h.List();
    for (size_t k = 0; k < l.size(); ++k) columns[k].push_back(l[k]);
  }
  std::vector<torch::Tensor> joined;
  for (const auto& c : columns) joined.push_back(torch::cat(c, 0));
  return FromList(joined);
}

HeadOutputs HeadOutputs::Detached() const {
  return {vel_mean.detach(), vel_log_std.detach(), pair_logits.detach(),
          power_logits.detach(), bw_logits.detach()};
}

namespace {
torch::Tensor Rows(const torch::Tensor& t, int64_t k) {
  return k == 1 ? t : t.slice(0, 0, t.size(0), k);
}
}  // namespace

HeadOutputs HeadOutputs::EveryRow(int64_t k) const {
  return {Rows(vel_mean, k), Rows(vel_log_std, k), Rows(pair_logits, k),
          Rows(power_logits, k), Rows(bw_logits, k)};
}

ActionBatch ActionBatch::EveryRow(int64_t k) const {
  return {Rows(vel, k),      Rows(pairing, k),  Rows(allowed, k),
          Rows(count_lo, k), Rows(count_hi, k), Rows(power, k),
          Rows(bandwidth, k)};
}

HeadOutputs HeadOutputs::Narrow(int64_t start, int64_t n) const {
  return {vel_mean.narrow(0, start, n), vel_log_std.narrow(0, start, n),
          pair_logits.narrow(0, start, n), power_logits.narrow(0, start, n),
          bw_logits.narrow(0, start, n)};
}

ActionBatch ActionBatch::Narrow(int64_t start, int64_t n) const {
  return {vel.narrow(0, start, n),      pairing.narrow(0, start, n),
          allowed.narrow(0, start, n),  count_lo.narrow(0, start, n),
          count_hi.narrow(0, start, n), power.narrow(0, start, n),
          bandwidth.narrow(0, start, n)};
}

std::vector<torch::Tensor> HeadOutputs::List() const {
  return {vel_mean, vel_log_std, pair_logits, power_logits, bw_logits};
}

HeadOutputs HeadOutputs::FromList(const std::vector<torch::Tensor>& l) {
  return {l.at(0), l.at(1), l.at(2), l.at(3), l.at(4)};
}

namespace {

// log sigmoid(l), stable for large |l| (log sigmoid(-l) = this - l).
inline double LogSigmoid(double l) {
  return -std::log1p(std::exp(-std::abs(l))) + std::min(l, 0.0);
}

// One row of the truncated pairing distribution: dp[n * (N + 1) + k] is
// the probability that k of GUs 0..n-1 are taken (rows 0..N); returns
// log P(x) and sets *z, the mass of the count window.
template <typename T>
double PairingRow(const T* logits, const bool* allowed, const T* x, int64_t N,
                  int64_t lo, int64_t hi, double* dp, double* z) {
  double numer = 0;
  std::fill_n(dp, N + 1, 0.0);
  dp[0] = 1.0;
  for (int64_t n = 0; n < N; ++n) {
    const double* prev = dp + n * (N + 1);
    double* next = dp + (n + 1) * (N + 1);
    double p = 0;
    if (allowed[n]) {
      const double l = static_cast<double>(logits[n]);
      const double lp1 = LogSigmoid(l);
      numer += x[n] > 0.5 ? lp1 : lp1 - l;
      p = std::exp(lp1);
    }
    next[0] = prev[0] * (1 - p);
    for (int64_t k = 1; k <= N; ++k)
      next[k] = prev[k] * (1 - p) + prev[k - 1] * p;
  }
  const double* last = dp + N * (N + 1);
  double mass = 0;
  for (int64_t k = std::max<int64_t>(lo, 0); k <= std::min(hi, N); ++k)
    mass += last[k];
  *z = mass;
  return numer - std::log(mass);
}

// d log P(x) / d logits of one row, times g: the numerator's x - sigmoid(l)
// and the window mass's adjoint swept back through the count DP.
template <typename T>
void PairingRowGrad(const T* logits, const bool* allowed, const T* x, int64_t N,
                    int64_t lo, int64_t hi, double g, double* dp, double* adj,
                    T* grad) {
  double z = 0;
  PairingRow(logits, allowed, x, N, lo, hi, dp, &z);
  // adj[k] = d z / d dp_n[k], from n = N down.
  for (int64_t k = 0; k <= N + 1; ++k)
    adj[k] = k >= lo && k <= hi && k <= N ? 1.0 : 0.0;
  for (int64_t n = N - 1; n >= 0; --n) {
    if (!allowed[n]) {  // p = 0: the step is the identity
      grad[n] = T(0);
      continue;
    }
    const double* prev = dp + n * (N + 1);
    const double l = static_cast<double>(logits[n]);
    const double p = std::exp(LogSigmoid(l));
    double dz_dp = adj[0] * -prev[0];
    for (int64_t k = 1; k <= N; ++k) dz_dp += adj[k] * (prev[k - 1] - prev[k]);
    for (int64_t k = 0; k <= N; ++k) adj[k] = adj[k] * (1 - p) + adj[k + 1] * p;
    const double xn = x[n] > 0.5 ? 1.0 : 0.0;
    grad[n] = static_cast<T>(g * ((xn - p) - dz_dp / z * p * (1 - p)));
  }
}

// log P(x) as one autograd node (differentiable in the logits), the same
// maths as PairingLogProbComposite: at N = 16 the composite is some 300
// small ops per pass.
class PairingLogProbFn : public torch::autograd::Function<PairingLogProbFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& logits_in,
                               const torch::Tensor& allowed_in,
                               const torch::Tensor& x_in,
                               const torch::Tensor& lo_in,
                               const torch::Tensor& hi_in) {
    const torch::Tensor logits = logits_in.contiguous();
    const torch::Tensor allowed = allowed_in.to(torch::kBool).contiguous();
    const torch::Tensor x = x_in.to(logits.scalar_type()).contiguous();
    const torch::Tensor lo = lo_in.to(torch::kLong).contiguous();
    const torch::Tensor hi = hi_in.to(torch::kLong).contiguous();
    const int64_t B = logits.size(0), N = logits.size(1);
    torch::Tensor out = torch::empty({B}, logits.options());
    std::vector<double> dp(static_cast<size_t>((N + 1) * (N + 1)));
    AT_DISPATCH_FLOATING_TYPES(logits.scalar_type(), "PairingLogProb", [&] {
      const scalar_t* l = logits.data_ptr<scalar_t>();
      const scalar_t* xv = x.data_ptr<scalar_t>();
      const bool* al = allowed.data_ptr<bool>();
      const int64_t* lop = lo.data_ptr<int64_t>();
      const int64_t* hip = hi.data_ptr<int64_t>();
      scalar_t* o = out.data_ptr<scalar_t>();
      double z = 0;
      for (int64_t b = 0; b < B; ++b) {
        o[b] =
            static_cast<scalar_t>(PairingRow(l + b * N, al + b * N, xv + b * N,
                                             N, lop[b], hip[b], dp.data(), &z));
      }
    });
    ctx->save_for_backward({logits_in});
    ctx->saved_data["allowed"] = allowed;
    ctx->saved_data["x"] = x;
    ctx->saved_data["lo"] = lo;
    ctx->saved_data["hi"] = hi;
    return out;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grad_out) {
    const torch::Tensor logits_in = ctx->get_saved_variables()[0];
    const torch::Tensor allowed = ctx->saved_data["allowed"].toTensor();
    const torch::Tensor x = ctx->saved_data["x"].toTensor();
    const torch::Tensor lo = ctx->saved_data["lo"].toTensor();
    const torch::Tensor hi = ctx->saved_data["hi"].toTensor();
    const torch::Tensor none;
    if (torch::GradMode::is_enabled()) {
      // create_graph: differentiate the composite, whose graph is
      // differentiable again.
      const torch::Tensor out =
          PairingLogProbComposite(logits_in, allowed, x, lo, hi);
      const auto grads = torch::autograd::grad(
          {out}, {logits_in}, {grad_out[0]}, /*retain_graph=*/true,
          /*create_graph=*/true);
      return {grads[0], none, none, none, none};
    }
    const torch::Tensor logits = logits_in.contiguous();
    const torch::Tensor g = grad_out[0].to(torch::kDouble).contiguous();
    const int64_t B = logits.size(0), N = logits.size(1);
    torch::Tensor grad = torch::empty_like(logits);
    std::vector<double> dp(static_cast<size_t>((N + 1) * (N + 1)));
    std::vector<double> adj(static_cast<size_t>(N + 2));
    AT_DISPATCH_FLOATING_TYPES(logits.scalar_type(), "PairingLogProbGrad", [&] {
      const scalar_t* l = logits.data_ptr<scalar_t>();
      const scalar_t* xv = x.data_ptr<scalar_t>();
      const bool* al = allowed.data_ptr<bool>();
      const int64_t* lop = lo.data_ptr<int64_t>();
      const int64_t* hip = hi.data_ptr<int64_t>();
      const double* gp = g.data_ptr<double>();
      scalar_t* gr = grad.data_ptr<scalar_t>();
      for (int64_t b = 0; b < B; ++b) {
        PairingRowGrad(l + b * N, al + b * N, xv + b * N, N, lop[b], hip[b],
                       gp[b], dp.data(), adj.data(), gr + b * N);
      }
    });
    return {grad, none, none, none, none};
  }
};

}  // namespace

torch::Tensor PairingLogProbComposite(const torch::Tensor& logits,
                                      const torch::Tensor& allowed,
                                      const torch::Tensor& x,
                                      const torch::Tensor& lo,
                                      const torch::Tensor& hi) {
  // Double precision: the count DP multiplies up to N probabilities.
  torch::Tensor l = logits.to(torch::kFloat64);
  torch::Tensor al = allowed.to(torch::kFloat64);
  torch::Tensor xd = x.to(torch::kFloat64);
  torch::Tensor lp1 = torch::nn::functional::logsigmoid(l);
  torch::Tensor lp0 = torch::nn::functional::logsigmoid(-l);
  torch::Tensor numer = (al * (xd * lp1 + (1 - xd) * lp0)).sum(1);
  const int64_t B = l.size(0), N = l.size(1);
  torch::Tensor p = torch::sigmoid(l) * al;  // 0 where not allowed
  // dp[:, k] = P(k of the GUs seen so far are taken), independent Bernoullis.
  torch::Tensor dp = torch::zeros({B, N + 1}, l.options());
  dp.select(1, 0).fill_(1.0);
  for (int64_t n = 0; n < N; ++n) {
    torch::Tensor pn = p.select(1, n).unsqueeze(1);
    torch::Tensor shifted =
        torch::cat({torch::zeros({B, 1}, l.options()), dp.narrow(1, 0, N)}, 1);
    dp = dp * (1 - pn) + shifted * pn;
  }
  torch::Tensor k =
      torch::arange(N + 1, torch::TensorOptions().dtype(torch::kLong))
          .unsqueeze(0);
  torch::Tensor window = (k >= lo.unsqueeze(1)) & (k <= hi.unsqueeze(1));
  torch::Tensor z = (dp * window.to(torch::kFloat64)).sum(1);
  return (numer - torch::log(z)).to(logits.scalar_type());
}

torch::Tensor PairingLogProb(const torch::Tensor& logits,
                             const torch::Tensor& allowed,
                             const torch::Tensor& x, const torch::Tensor& lo,
                             const torch::Tensor& hi) {
  TORCH_CHECK(logits.dim() == 2 && logits.device().is_cpu(),
              "PairingLogProb: logits must be [B, N] on the CPU");
  return PairingLogProbFn::apply(logits, allowed, x, lo, hi);
}

LogProbs ComputeLogProbs(const HeadOutputs& h, const ActionBatch& a) {
  LogProbs out;
  torch::Tensor std = h.vel_log_std.exp();
  torch::Tensor z = (a.vel - h.vel_mean) / std;
  out.vel = (-0.5 * z * z - h.vel_log_std - kLogSqrt2Pi).sum(1);
  out.pairing = PairingLogProb(h.pair_logits, a.allowed, a.pairing, a.count_lo,
                               a.count_hi);
  out.power = torch::log_softmax(h.power_logits, 1)
                  .gather(1, a.power.unsqueeze(1))
                  .squeeze(1);
  out.bandwidth = torch::log_softmax(h.bw_logits, 1)
                      .gather(1, a.bandwidth.unsqueeze(1))
                      .squeeze(1);
  out.total = out.vel + out.pairing + out.power + out.bandwidth;
  return out;
}

namespace {
torch::Tensor CategoricalKl(const torch::Tensor& old_logits,
                            const torch::Tensor& new_logits) {
  torch::Tensor lo = torch::log_softmax(old_logits, 1);
  torch::Tensor ln = torch::log_softmax(new_logits, 1);
  return (lo.exp() * (lo - ln)).sum(1);
}
}  // namespace

torch::Tensor JointKl(const HeadOutputs& o, const HeadOutputs& n,
                      const ActionBatch& a,
                      const torch::Tensor& old_pair_logp) {
  // Gaussian, diagonal: log(sn/so) + (so^2 + (mo - mn)^2) / (2 sn^2) - 1/2.
  torch::Tensor var_o = (2 * o.vel_log_std).exp();
  torch::Tensor var_n = (2 * n.vel_log_std).exp();
  torch::Tensor kl_vel =
      (n.vel_log_std - o.vel_log_std +
       (var_o + (o.vel_mean - n.vel_mean).pow(2)) / (2 * var_n) - 0.5)
          .sum(1);
  torch::Tensor new_pair = PairingLogProb(n.pair_logits, a.allowed, a.pairing,
                                          a.count_lo, a.count_hi);
  torch::Tensor log_r = new_pair - old_pair_logp;
  torch::Tensor kl_pair = torch::expm1(log_r) - log_r;
  return kl_vel + kl_pair + CategoricalKl(o.power_logits, n.power_logits) +
         CategoricalKl(o.bw_logits, n.bw_logits);
}

OutputFisher::OutputFisher(const HeadOutputs& o, const ActionBatch& a) {
  torch::NoGradGuard no_grad;
  inv_var_ = (-2 * o.vel_log_std).exp();
  power_p_ = torch::softmax(o.power_logits, 1);
  bw_p_ = torch::softmax(o.bw_logits, 1);
  inv_rows_ = 1.0 / static_cast<double>(o.vel_mean.size(0));
  {
    torch::AutoGradMode grad(true);
    torch::Tensor logits = o.pair_logits.detach().requires_grad_(true);
    torch::Tensor lp =
        PairingLogProb(logits, a.allowed, a.pairing, a.count_lo, a.count_hi);
    pair_score_ = torch::autograd::grad({lp.sum()}, {logits})[0].detach();
  }
}

HeadOutputs OutputFisher::Apply(const HeadOutputs& u) const {
  auto categorical = [](const torch::Tensor& p, const torch::Tensor& v) {
    return p * (v - (p * v).sum(1, true));
  };
  HeadOutputs out;
  out.vel_mean = u.vel_mean * inv_var_ * inv_rows_;
  out.vel_log_std = u.vel_log_std * (2 * inv_rows_);
  out.pair_logits =
      pair_score_ * ((pair_score_ * u.pair_logits).sum(1, true) * inv_rows_);
  out.power_logits = categorical(power_p_, u.power_logits) * inv_rows_;
  out.bw_logits = categorical(bw_p_, u.bw_logits) * inv_rows_;
  return out;
}

double OutputFisher::Quadratic(const HeadOutputs& u) const {
  const std::vector<torch::Tensor> ul = u.List(), hl = Apply(u).List();
  double s = 0;
  for (size_t i = 0; i < ul.size(); ++i)
    s += (ul[i] * hl[i]).sum().item<double>();
  return s;
}

torch::Tensor JointEntropy(const HeadOutputs& h,
                           const torch::Tensor& pair_logp) {
  torch::Tensor ent_vel = (h.vel_log_std + 0.5 + kLogSqrt2Pi).sum(1);
  auto cat_ent = [](const torch::Tensor& logits) {
    torch::Tensor lp = torch::log_softmax(logits, 1);
    return -(lp.exp() * lp).sum(1);
  };
  return ent_vel - pair_logp + cat_ent(h.power_logits) + cat_ent(h.bw_logits);
}

}  // namespace gamatr::rl
