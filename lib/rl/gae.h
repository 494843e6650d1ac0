// Generalised advantage estimation with time-limit bootstrapping, and the
// running value normaliser.
// Thread safety: Gae is pure; ValueNorm is a module (not thread-safe).
#ifndef GAMATR_RL_GAE_H_
#define GAMATR_RL_GAE_H_

#include <torch/torch.h>

namespace gamatr::rl {

// All tensors [T, ...] over time (any trailing batch shape, equal for all):
//   rewards      r_t
//   values       V(s_t)
//   next_values  V(s_{t+1}); at an episode cut by the time limit, the value
//                of the final observation (the bootstrap)
//   terminal     1 where s_{t+1} is terminal (next value not used)
//   episode_end  1 where the episode ends after step t (terminal or time
//                limit): the recursion does not cross it
// delta_t = r_t + gamma (1 - terminal_t) next_values_t - values_t,
// A_t = delta_t + gamma lambda (1 - episode_end_t) A_{t+1}.
struct GaeResult {
  torch::Tensor advantages;
  torch::Tensor returns;  // advantages + values
};
GaeResult Gae(const torch::Tensor& rewards, const torch::Tensor& values,
              const torch::Tensor& next_values, const torch::Tensor& terminal,
              const torch::Tensor& episode_end, double gamma, double lambda);

// Running mean / variance of value targets per output (HARL's ValueNorm):
// debiased exponential moving averages with factor beta.
class ValueNormImpl : public torch::nn::Module {
 public:
  ValueNormImpl(int64_t dim, double beta = 0.99999, double eps = 1e-5);
  void Update(const torch::Tensor& x);  // x: [..., dim]
  torch::Tensor Normalize(const torch::Tensor& x) const;
  torch::Tensor Denormalize(const torch::Tensor& x) const;
  torch::Tensor Mean() const;
  torch::Tensor Var() const;

 private:
  double beta_, eps_;
  torch::Tensor running_mean_, running_mean_sq_, debias_;
};
TORCH_MODULE(ValueNorm);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_GAE_H_
