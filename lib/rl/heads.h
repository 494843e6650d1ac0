// Distributions of the actor's four action heads (SPEC section 2) and their
// log-probabilities, entropies and KL divergences, batched over rows.
//
// Pairing: one Bernoulli per GU, truncated to the feasible sets of the
// sequential-pairing mask {x : x_n = 0 where not allowed,
// lo <= sum(x) <= hi} and renormalised by the Poisson-binomial mass of that
// count window:  P(x) = prod_n p_n^x_n (1 - p_n)^(1 - x_n) / Z,
// Z = P_{independent}(lo <= |x| <= hi) over the allowed GUs.
// This is exactly the distribution SamplePairing draws from, so the
// log-probability used for learning is that of the executed action.
//
// KL(old || new) of the joint action is the sum over heads: exact for the
// Gaussian and the categoricals; for the pairing head (2^N sets) the
// unbiased, non-negative per-sample estimate (r - 1) - log r with
// r = P_new(x) / P_old(x), x drawn from the old policy (the batch). Its
// value and gradient vanish at new = old and its Hessian there is the
// Fisher information of the pairing head.
// Thread safety: pure functions.
#ifndef GAMATR_RL_HEADS_H_
#define GAMATR_RL_HEADS_H_

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "rl/policy_net.h"

namespace gamatr::rl {

// Raw head outputs of an actor for a batch of B observations.
struct HeadOutputs {
  torch::Tensor vel_mean;      // [B, 3]
  torch::Tensor vel_log_std;   // [B, 3] (broadcast of the learned log-std)
  torch::Tensor pair_logits;   // [B, N]
  torch::Tensor power_logits;  // [B, 4]
  torch::Tensor bw_logits;     // [B, 4]
  HeadOutputs Detached() const;
  // Rows 0, k, 2k, ...
  HeadOutputs EveryRow(int64_t k) const;
  // Rows [start, start + n).
  HeadOutputs Narrow(int64_t start, int64_t n) const;
  // The five tensors in the order above, and back.
  std::vector<torch::Tensor> List() const;
  static HeadOutputs FromList(const std::vector<torch::Tensor>& l);
  // The rows of `parts` one after another (each tensor joined along dim 0).
  static HeadOutputs Cat(const std::vector<HeadOutputs>& parts);
};

// Actions of a batch, as tensors.
struct ActionBatch {
  torch::Tensor vel;        // [B, 3] float, the unclipped Gaussian sample
  torch::Tensor pairing;    // [B, N] float 0/1
  torch::Tensor allowed;    // [B, N] bool
  torch::Tensor count_lo;   // [B] long
  torch::Tensor count_hi;   // [B] long
  torch::Tensor power;      // [B] long, 0..3 (paper option - 1)
  torch::Tensor bandwidth;  // [B] long, 0..3
  // Rows 0, k, 2k, ...
  ActionBatch EveryRow(int64_t k) const;
  // Rows [start, start + n).
  ActionBatch Narrow(int64_t start, int64_t n) const;
};

// Per-head log-probabilities [B] and their sum.
struct LogProbs {
  torch::Tensor vel, pairing, power, bandwidth, total;
};
LogProbs ComputeLogProbs(const HeadOutputs& h, const ActionBatch& a);

// log P(x) of the truncated pairing distribution, [B], differentiable in
// the logits.
torch::Tensor PairingLogProb(const torch::Tensor& logits,
                             const torch::Tensor& allowed,
                             const torch::Tensor& x, const torch::Tensor& lo,
                             const torch::Tensor& hi);
// The same as a composite of tensor ops (the count DP one GU at a time):
// the reference PairingLogProb is tested against, and what its backward
// differentiates when a graph of the gradient is asked for.
torch::Tensor PairingLogProbComposite(const torch::Tensor& logits,
                                      const torch::Tensor& allowed,
                                      const torch::Tensor& x,
                                      const torch::Tensor& lo,
                                      const torch::Tensor& hi);

// Per-sample KL(old || new) of the joint action [B] (see file comment).
// `old_pair_logp` is log P_old(x) of the batch's pairing, detached.
torch::Tensor JointKl(const HeadOutputs& old_h, const HeadOutputs& new_h,
                      const ActionBatch& a, const torch::Tensor& old_pair_logp);

// The Hessian of the mean JointKl(old || new) w.r.t. the head outputs at
// new = old, applied to a direction u given per head (u's shapes are those
// of the outputs). It is block diagonal per sample: 1 / var for the
// velocity mean, 2 for the log-std, diag(p) - p p^T for the categoricals,
// and s s^T for the pairing head, s = d log P_old(x) / d logits (the KL's
// gradient vanishes at new = old, so this is the whole Hessian). Divided
// by B, as the KL is a mean over rows. With the Jacobian J of the outputs
// w.r.t. the parameters, J^T H J is the Fisher of the policy.
class OutputFisher {
 public:
  OutputFisher(const HeadOutputs& old_h, const ActionBatch& a);
  HeadOutputs Apply(const HeadOutputs& u) const;
  // <u, H u>, summed over the heads: with u = J v, the curvature v^T F v.
  double Quadratic(const HeadOutputs& u) const;

 private:
  torch::Tensor inv_var_;     // [B, 3]
  torch::Tensor pair_score_;  // [B, N]
  torch::Tensor power_p_, bw_p_;
  double inv_rows_ = 1.0;
};

// Per-sample entropy [B]: exact for Gaussian and categoricals, -log P(x) for
// the pairing head (an unbiased estimate under the behaviour policy).
torch::Tensor JointEntropy(const HeadOutputs& h,
                           const torch::Tensor& pair_logp);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_HEADS_H_
