// The Jacobian of an actor's head outputs with respect to its parameters,
// applied to vectors without an autograd graph.
//
// At the batch sizes of a trust-region step (tens to thousands of rows, a
// few thousand parameters) the conjugate-gradient loop's cost is the
// per-op bookkeeping of LibTorch's forward-mode (J v) and reverse-mode
// (J^T u) autograd, not the arithmetic. ActorJacobian keeps the
// activations of one forward pass and applies J and J^T with plain tensor
// ops: the same maths as autograd through ActorImpl::forward (the layer
// norms, ReLUs, the pairing, velocity-pool and GU-set terms and the
// broadcast log-std), equal to it up to float rounding
// (actor_jacobian_test.cc checks every combination of the GU terms).
//
// Flat parameter vectors are in the order of actor->parameters().
// Thread safety: const methods may run concurrently; the actor's
// parameters must not change while the object is in use (it keeps views of
// them).
#ifndef GAMATR_RL_ACTOR_JACOBIAN_H_
#define GAMATR_RL_ACTOR_JACOBIAN_H_

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "rl/actor.h"
#include "rl/heads.h"

namespace gamatr::rl {

class ActorJacobian {
 public:
  // Runs the forward pass of `actor` on `obs` [B, D] and keeps what the
  // products need.
  ActorJacobian(const Actor& actor, const torch::Tensor& obs);

  // J v: the head outputs' tangents for a parameter tangent `v` [P].
  HeadOutputs Apply(const torch::Tensor& v) const;
  // J^T u: the flat parameter gradient [P] of <u, outputs>.
  torch::Tensor Transpose(const HeadOutputs& u) const;

  int64_t num_params() const { return num_params_; }

 private:
  struct Param {
    torch::Tensor value;  // detached view of the parameter
    int64_t offset = 0;   // in the flat vector
  };
  struct LayerNormCache {
    torch::Tensor xhat;  // [B, H]
    torch::Tensor rstd;  // [B, 1]
    int weight = -1, bias = -1;
  };
  struct BodyLayer {
    torch::Tensor input;  // [B, in]
    torch::Tensor mask;   // [B, h]: ReLU's pass (pre-activation > 0)
    int weight = -1, bias = -1;
    LayerNormCache norm;
  };
  struct HeadLinear {
    int weight = -1, bias = -1;
  };

  int Index(const std::string& name) const;
  torch::Tensor Tangent(const torch::Tensor& v, int p) const;
  // The parameter tangents of a LayerNorm's output, given its input's.
  torch::Tensor NormTangent(const LayerNormCache& c, const torch::Tensor& dx,
                            const torch::Tensor& v) const;
  // The input's gradient of a LayerNorm; its parameters' into *grads.
  torch::Tensor NormTranspose(const LayerNormCache& c, const torch::Tensor& g,
                              bool need_input,
                              std::vector<torch::Tensor>* grads) const;
  torch::Tensor LinearTangent(const HeadLinear& l, const torch::Tensor& x,
                              const torch::Tensor& dx,
                              const torch::Tensor& v) const;
  void LinearTranspose(const HeadLinear& l, const torch::Tensor& x,
                       const torch::Tensor& g,
                       std::vector<torch::Tensor>* grads) const;

  std::vector<std::string> names_;
  std::vector<Param> params_;
  int64_t num_params_ = 0;
  int64_t rows_ = 0;
  LayerNormCache in_norm_;
  std::vector<BodyLayer> body_;
  torch::Tensor features_;  // [B, h]: the body's output
  HeadLinear vel_, pair_, power_, bw_;
  int log_std_ = -1;
  // The GU terms (unset when off).
  torch::Tensor blocks_;  // [B, N, S]
  bool pair_gu_on_ = false, vel_pool_on_ = false, gu_set_on_ = false;
  HeadLinear pair_gu_, vel_pool_score_, vel_pool_, gu_set_, gu_set_out_;
  torch::Tensor pool_weights_;  // [B, N, 1]
  torch::Tensor pool_mean_;     // [B, S]
  torch::Tensor set_mask_;      // [B, N, H]
  torch::Tensor set_mean_;      // [B, H]
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_ACTOR_JACOBIAN_H_
