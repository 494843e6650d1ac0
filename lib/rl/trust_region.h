// The trust-region step of TRPO / HATRPO on one module's parameters:
// flat parameters, Fisher-vector products (double backprop of the mean KL,
// or a Gauss-Newton product of the model's output-space Fisher),
// conjugate gradient, the step size of the quadratic model, and a
// backtracking line search that accepts a step only if
//   KL <= kl_threshold, improvement > 0, improvement / expected >= accept_ratio
// (or, in the penalty form, if L - C * KL_max improves with that ratio);
// otherwise the old parameters are restored. A trial over the KL bound
// sets the next one's size from its KL (ls_kl_rescale).
// Thread safety: functions mutate the given parameters; callers serialise.
#ifndef GAMATR_RL_TRUST_REGION_H_
#define GAMATR_RL_TRUST_REGION_H_

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace gamatr::rl {

struct TrustRegionOptions {
  // delta, the bound on the mean KL of a step; 0.02: the sweep of
  // train.kl_threshold in docs/benchmarks.md.
  double kl_threshold = 0.02;
  int cg_iters = 10;
  double cg_damping = 0.1;
  double ls_coef = 0.8;  // step fraction multiplier per backtrack
  int ls_steps = 10;
  double accept_ratio = 0.5;
  // On a trial whose mean KL exceeds the bound, the next fraction is at
  // most ls_kl_rescale * sqrt(kl_threshold / KL) times this one's: the
  // quadratic model's fraction for a KL of ls_kl_rescale^2 times the bound,
  // from the KL just measured. The line search then does not backtrack
  // ls_coef at a time from a step several times too long. 0: plain
  // backtracking. Not used in the penalty form.
  double ls_kl_rescale = 0.95;
  // Penalty form of the paper: maximise L - penalty_c * KL_max instead of
  // constraining the mean KL. penalty_c is set per update by the caller
  // (C = 4 gamma max|A| / (1 - gamma)^2).
  bool penalty = false;
  double penalty_c = 0.0;
};

// Solves A x = b for symmetric positive-definite A given as a product.
torch::Tensor ConjugateGradient(
    const std::function<torch::Tensor(const torch::Tensor&)>& Avp,
    const torch::Tensor& b, int iters, double residual_tol = 1e-10);

// Flattened gradient of scalar y w.r.t. params (zeros for unused params).
torch::Tensor FlatGrad(const torch::Tensor& y,
                       const std::vector<torch::Tensor>& params,
                       bool create_graph = false, bool retain_graph = false);

torch::Tensor FlatParams(const std::vector<torch::Tensor>& params);
void SetFlatParams(const std::vector<torch::Tensor>& params,
                   const torch::Tensor& flat);

// F v + damping v, with F the Hessian of kl_fn() (mean KL, zero and flat at
// the current parameters) computed by double backprop.
torch::Tensor FisherVectorProduct(const std::function<torch::Tensor()>& kl_fn,
                                  const std::vector<torch::Tensor>& params,
                                  const torch::Tensor& v, double damping);

// F v with F = J^T H J: J the Jacobian w.r.t. `params` of a model's
// outputs (a list of tensors returned by `forward`) and H an output-space
// curvature given as a product on the same list of shapes. The outputs'
// graph is built once, in the constructor. Each product is one forward pass
// in forward-mode AD for J v (the tangent v set on the parameters) and one
// backward pass for J^T (H J v). Used with the policy's OutputFisher, it is
// the Hessian of the mean KL at the current parameters without
// differentiating the KL twice.
// Thread safety: not thread-safe (sets forward gradients on the parameters
// while a product runs).
class GaussNewtonProduct {
 public:
  using ForwardFn = std::function<std::vector<torch::Tensor>()>;
  using OutputProduct = std::function<std::vector<torch::Tensor>(
      const std::vector<torch::Tensor>&)>;
  // J v alone: the outputs' derivatives along the flat tangent v, one
  // forward pass in forward-mode AD, without a graph. Gives the curvature
  // v^T F v = <J v, H J v> without a backward pass.
  static std::vector<torch::Tensor> JacobianVector(
      const ForwardFn& forward, const std::vector<torch::Tensor>& params,
      const torch::Tensor& v);
  GaussNewtonProduct(ForwardFn forward, std::vector<torch::Tensor> params,
                     OutputProduct h);
  torch::Tensor operator()(const torch::Tensor& v) const;

 private:
  ForwardFn forward_;
  std::vector<torch::Tensor> params_, outputs_;
  OutputProduct h_;
};

// A Fisher-vector product without damping (see TrustRegionStep).
using FisherProduct = std::function<torch::Tensor(const torch::Tensor&)>;

struct TrustRegionResult {
  bool accepted = false;
  int backtracks = 0;      // line-search iterations used
  double kl = 0;           // mean KL at the accepted (or last tried) step
  double improvement = 0;  // surrogate improvement at that step
  double expected = 0;     // first-order expected improvement, full step
  double grad_norm = 0;
};

// The line search's view of a trial step: the surrogate L, the mean KL
// (old || trial) and its max over samples (the penalty form's).
struct LineSearchPoint {
  double surrogate = 0, kl = 0, kl_max = 0;
};

// L and its gradient w.r.t. the parameters, flat.
struct SurrogateGradient {
  double value = 0;
  torch::Tensor grad;
};

// One trust-region step on `params`.
struct TrustRegionProblem {
  std::vector<torch::Tensor> params;
  // L (to maximise) and dL/dparams at the current parameters (the learner
  // sums them over row chunks).
  std::function<SurrogateGradient()> gradient;
  // L and the KL at the current parameters, called without a graph (one
  // forward pass in the learner).
  std::function<LineSearchPoint()> evaluate;
  // F v (no damping) at the parameters the step starts from, for the
  // conjugate gradient. It may be estimated on a subsample of the batch.
  FisherProduct fisher;
  // Optional: v^T F v (no damping) on the batch `evaluate` checks the KL
  // on. The step size comes from it when set, from `fisher` otherwise: a
  // subsample's Fisher underestimates the curvature along the direction
  // its own conjugate gradient found, and the line search would then
  // backtrack from a step whose KL is several times the bound.
  std::function<double(const torch::Tensor&)> curvature;
};
TrustRegionResult TrustRegionStep(const TrustRegionProblem& problem,
                                  const TrustRegionOptions& options);

// The same step from closures: surrogate_fn: L at the current parameters;
// kl_fn: mean KL(old || current), whose double backprop gives the
// Fisher-vector products; kl_max_fn: max over samples (penalty form only;
// may be null otherwise).
TrustRegionResult TrustRegionStep(
    const std::vector<torch::Tensor>& params,
    const std::function<torch::Tensor()>& surrogate_fn,
    const std::function<torch::Tensor()>& kl_fn,
    const std::function<torch::Tensor()>& kl_max_fn,
    const TrustRegionOptions& options);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_TRUST_REGION_H_
