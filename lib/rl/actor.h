// Actor: one agent's policy network with the four heads of SPEC section 2.
//
// obs -> LayerNorm -> [Linear -> ReLU -> LayerNorm] x len(hidden) -> heads:
// velocity mean (3, learned state-independent log-std), pairing logits (N),
// power-option logits (4), bandwidth-option logits (4); with pair_shared the
// pairing logits gain a term shared over GUs, pair_gu applied to each GU's
// observation block, and with vel_pool the velocity mean gains a map of an
// attention-weighted mean of the GU blocks, and with gu_set the velocity
// and option heads gain a term through a hidden layer shared over the GU
// blocks, pooled by the mean (see PolicyNetOptions). Orthogonal
// init (gain sqrt(2) on hidden layers, `output_gain` on the heads), zero
// biases. Thread safety: a module is not safe for concurrent use; use one per
// thread.
#ifndef GAMATR_RL_ACTOR_H_
#define GAMATR_RL_ACTOR_H_

#include <torch/torch.h>

#include <vector>

#include "common/status.h"
#include "rl/heads.h"
#include "rl/policy_net.h"

namespace gamatr::rl {

struct ActorOptions {
  // The layers and their shapes: as the acting copy's (rl/actor_shape.h
  // ActorNetOptions makes them from a run's actor shape).
  PolicyNetOptions net;
  double output_gain = 0.01;
  double init_log_std = -0.6931471805599453;  // std 0.5
  // With a residual base (net.residual), the probability the base's option
  // starts at on each option head: option 0 where options count from the
  // base's, even where the base flies the actor's own (greedy-search:own).
  // Its bias starts at log(3 p / (1 - p)), the other options' at 0.
  double residual_option_prob = 0.9;
};

class ActorImpl : public torch::nn::Module {
 public:
  explicit ActorImpl(const ActorOptions& options);
  HeadOutputs forward(const torch::Tensor& obs);
  const ActorOptions& options() const { return options_; }

 private:
  ActorOptions options_;
  torch::nn::LayerNorm in_norm_{nullptr};
  torch::nn::Sequential body_{nullptr};
  torch::nn::Linear vel_{nullptr}, pair_{nullptr}, power_{nullptr},
      bw_{nullptr}, pair_gu_{nullptr}, vel_pool_score_{nullptr},
      vel_pool_{nullptr}, gu_set_{nullptr}, gu_set_out_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(Actor);

// The acting copy of an actor: a PolicyNet of the same shape holding its
// current parameters.
Status CopyToPolicyNet(const Actor& actor, PolicyNet* net);

// Orthogonal initialisation of a Linear layer with zero bias.
void InitLinear(torch::nn::Linear& layer, double gain);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_ACTOR_H_
