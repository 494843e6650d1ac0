// PolicyNet: an actor's forward pass and the log-probability of an action,
// for acting, in Eigen and without LibTorch. It has the layers and the
// parameter names of ActorImpl (rl/actor.h), in its order:
//   log_std                          [3]
//   in_norm.{weight,bias}            LayerNorm(D)
//   body.{3i}.{weight,bias}          Linear(h_{i-1}, h_i), then ReLU
//   body.{3i+2}.{weight,bias}        LayerNorm(h_i)
//   vel, pair, power, bw .{weight,bias}  the heads
//   pair_gu.{weight,bias}            Linear(gu_stride, 1), with pair_shared
//   vel_pool_score.{weight,bias}     Linear(gu_stride, 1), with vel_pool
//   vel_pool.{weight,bias}           Linear(gu_stride, 3), with vel_pool
//   gu_set.{weight,bias}             Linear(gu_stride, gu_set), with gu_set
//   gu_set_out.{weight,bias}         Linear(gu_set, 11), with gu_set
// so a sim process loads the learner's published weights into it, and the
// in-process rollout copies the learner's actors into it: every rollout
// path acts through this one implementation. Its outputs agree with the
// LibTorch actor's to float rounding (rl/policy_net_test.cc).
//
// The pairing distribution and its sampler (SPEC section 2) are here too,
// as plain functions: rl/heads.h evaluates the same distribution in
// LibTorch for learning.
// Thread safety: Forward uses no state but the parameters; Set* mutate
// them, so callers serialise a net's updates with its use.
#ifndef GAMATR_RL_POLICY_NET_H_
#define GAMATR_RL_POLICY_NET_H_

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"

namespace gamatr::env {
class Policy;
}

namespace gamatr::rl {

constexpr int kVelDim = 3;
constexpr int kNumOptions = 4;
// The gu_set term's outputs: velocity, power and bandwidth logits.
constexpr int kGuSetOut = kVelDim + 2 * kNumOptions;
// log sqrt(2 pi), of the Gaussian velocity's density (here and rl/heads).
constexpr double kLogSqrt2Pi = 0.91893853320467274178;

struct PolicyNetOptions {
  int obs_dim = 0;
  int num_gus = 0;
  std::vector<int64_t> hidden = {128, 128};
  // GU n's observation block is obs[gu_base + n gu_stride, + gu_stride);
  // the terms over the blocks need gu_stride > 0.
  int gu_base = 0;
  int gu_stride = 0;
  // A pairing term shared over GUs: GU n's logit gains pair_gu(block n),
  // one linear map for every n.
  bool pair_shared = false;
  // A velocity term pooled over GUs: the velocity mean gains
  // vel_pool(sum_n w_n block_n), w = softmax_n(vel_pool_score(block n)),
  // so it can steer to a weighted centroid of GU offsets (of the free GUs,
  // or those the margin favours) with a few weights.
  bool vel_pool = false;
  // A term over the GUs' blocks through a shared hidden layer of this width
  // (0: none): f = mean_n ReLU(gu_set(block n)), and gu_set_out(f) adds 3
  // to the velocity mean, 4 to the power and 4 to the bandwidth logits. A
  // function of each GU's offset before the mean, so the velocity and the
  // options can follow sums over the GUs of nonlinear functions of their
  // offsets (as the gradient of a reward over them is).
  int gu_set = 0;
  // A residual actor (""" or a built-in policy of env/policies.h that has
  // a deterministic action: nearest, greedy, greedy-search,
  // greedy-search:POWER,BANDWIDTH). The net's velocity is added to the
  // base's for the pairing the net drew, and its options count from the
  // base's (option k: the base's + k, mod 4), so a net whose output is 0 and
  // whose option 0 is certain plays the base (rl/policy.h EnvActionOf). No
  // parameter depends on it.
  std::string residual{};

  // OK if the shapes are positive and, with any GU term, the blocks
  // (gu_stride > 0) lie inside the observation; the error names the field.
  Status Validate() const;
};
// The same layers with the same shapes and the same residual base (every
// field above).
bool SameShape(const PolicyNetOptions& a, const PolicyNetOptions& b);

// Head outputs of K observations, row-major.
struct PolicyHeads {
  int K = 0;
  std::vector<float> vel_mean;      // K x 3
  std::vector<float> log_std;       // 3 (state independent)
  std::vector<float> pair_logits;   // K x N
  std::vector<float> power_logits;  // K x 4
  std::vector<float> bw_logits;     // K x 4
};

class PolicyNet {
 public:
  PolicyNet() = default;
  // Zero parameters of the given shape (LayerNorm weights zero too: set
  // them before use).
  explicit PolicyNet(const PolicyNetOptions& options);
  const PolicyNetOptions& options() const { return options_; }
  // The residual base of options().residual, or null without one (or if
  // the options did not validate).
  const env::Policy* residual_base() const { return residual_base_.get(); }

  // The parameters, in ActorImpl's order (views valid while the net is).
  struct ParamView {
    std::string name;
    std::vector<int64_t> shape;
    const float* data;
    size_t size;
  };
  std::vector<ParamView> Parameters() const;
  // Copies one parameter; the name must be one of Parameters() and `shape` its
  // shape (the error names the tensor).
  Status Set(const std::string& name, const std::vector<int64_t>& shape,
             const float* data);

  // The heads of K observations obs[K x D].
  void Forward(const float* obs, int K, PolicyHeads* out) const;

 private:
  struct Linear {
    int in = 0, out = 0;
    std::vector<float> weight;  // out x in, row-major
    std::vector<float> bias;    // out
  };
  struct Norm {
    std::vector<float> weight, bias;
  };
  // Calls f(name, shape, data) for every parameter in ActorImpl's order
  // until f returns false; `data` is the tensor's vector, const when `self`
  // is. One template for Parameters() and Set().
  template <typename Self, typename F>
  static void ForEachParam(Self& self, F&& f);
  // Adds the gu_set term of K observations to `out`'s heads.
  void AddGuSet(const float* obs, int K, PolicyHeads* out) const;

  PolicyNetOptions options_;
  Norm in_norm_;
  std::vector<Linear> body_;
  std::vector<Norm> body_norm_;
  Linear vel_, pair_, power_, bw_, pair_gu_, vel_pool_score_, vel_pool_,
      gu_set_, gu_set_out_;
  std::vector<float> log_std_;
  std::shared_ptr<const env::Policy> residual_base_;  // shared by copies
};

// log P(x) of the truncated pairing distribution of one row (in double:
// the count DP multiplies up to N probabilities).
double PairingLogProbRow(const float* logits, const uint8_t* allowed,
                         const uint8_t* x, int N, int lo, int hi);

// The joint log-probability of row k's action under `h` (as
// ComputeLogProbs in rl/heads.h): Gaussian velocity, pairing, power and
// bandwidth options (0..3).
float JointLogProbRow(const PolicyHeads& h, int k, int N, const float* vel,
                      const uint8_t* pairing, const uint8_t* allowed, int lo,
                      int hi, int power, int bandwidth);

// Draws a pairing from the truncated distribution by sequential conditional
// sampling (exact). p: N probabilities; allowed: N flags; u: N uniforms in
// (0, 1); out: N bytes. Requires lo <= hi <= number allowed.
void SamplePairing(const double* p, const uint8_t* allowed, int N, int lo,
                   int hi, const double* u, uint8_t* out);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_POLICY_NET_H_
