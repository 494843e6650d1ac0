// Learner: the actors of all agents, the critic, the value normaliser and
// the optimisers of one training run, and the update of SPEC section 3 /
// the paper's Algorithm 1 for the chosen algorithm.
//
// One Update(batch) = value targets by GAE (time-limit bootstrapped),
// actor updates (PPO-clip, simultaneous or sequential trust-region steps),
// then critic epochs. Agents have their own rewards, so every critic has one
// value output per agent and agent m's advantage comes from its own reward;
// in the sequential algorithms it is weighted by the compounding factor
// prod_{j updated before m} pi_j^new(a_j|o_j) / pi_j^old(a_j|o_j).
// Checkpoints hold everything needed to continue bit-identically.
// Thread safety: not thread-safe.
#ifndef GAMATR_RL_LEARNER_H_
#define GAMATR_RL_LEARNER_H_

#include <torch/torch.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"
#include "env/params.h"
#include "rl/actor.h"
#include "rl/batch.h"
#include "rl/critic.h"
#include "rl/gae.h"
#include "rl/options.h"
#include "rl/trust_region.h"

namespace gamatr::rl {

struct AgentUpdateStats {
  int agent = 0;
  bool accepted = true;  // trust region: step accepted
  int backtracks = 0;
  double kl = 0;           // mean KL(old || new) after the update
  double improvement = 0;  // surrogate improvement
  // Per-sample weight of this agent's advantage: the compounding factor of
  // the agents updated before it (ones unless sequential).
  torch::Tensor factor;
};

struct UpdateStats {
  double critic_loss = 0;
  double value_mean = 0;                 // mean denormalised value
  std::vector<int> order;                // agent update order
  std::vector<AgentUpdateStats> agents;  // in update order
  // Wall time of the update's phases: values and GAE targets, the actors,
  // the critic epochs.
  double values_s = 0, actors_s = 0, critic_s = 0;
};

// What one imitation step measured, per agent not frozen (in index
// order), on its last epoch's forward pass: the velocity mean's squared
// error, the pairing's negative log-likelihood, and the share of rows whose
// most likely power and bandwidth options are the imitated ones.
struct ImitationStats {
  struct Agent {
    int agent = 0;
    double vel_mse = 0, pairing_nll = 0, power_match = 0, bandwidth_match = 0;
  };
  std::vector<Agent> agents;
  double critic_loss = 0;
};

class Learner {
 public:
  // The run's shape comes from the env parameters (M, N, observation dim).
  static Status Create(const TrainOptions& options,
                       const env::EnvParams& params, uint64_t seed,
                       std::unique_ptr<Learner>* out);

  Status Update(const RolloutBatch& batch, UpdateStats* stats);
  // Imitation (train.imitate, rl/imitation.h): fits the actors not frozen
  // to the actions of `batch`, another policy's play, and the critic to
  // its returns. Per agent, `epochs` Adam steps at `lr` on the sum of the
  // pairing's and the two options' negative log-likelihoods and the
  // velocity mean's squared error (the learned log-std is left as it is,
  // so the imitating policy still explores); then the critic's epochs as
  // in Update. Counts no iteration; the version advances by one.
  Status Imitate(const RolloutBatch& batch, int epochs, double lr,
                 ImitationStats* stats);
  // Agents whose actors Update leaves untouched, one flag per agent (empty:
  // none): a best-response run trains one agent against the others' fixed
  // policies. The critic still fits every agent's value.
  Status SetFrozen(const std::vector<bool>& frozen);
  // Counts an iteration without changing the policy (the version stays):
  // collection-only runs such as throughput benchmarks.
  void SkipUpdate() { ++iteration_; }

  int num_agents() const { return M_; }
  Actor& actor(int m) { return actors_[m]; }
  const std::vector<Actor>& actors() const { return actors_; }
  Critic& critic() { return critic_; }
  int64_t iteration() const { return iteration_; }
  // Version of the current actors: 0 at start, +1 per Update.
  int64_t version() const { return version_; }
  const TrainOptions& options() const { return options_; }

  // Atomic checkpoint (temp file, fsync, rename).
  // Also writes the policy file PolicyFilePath(path) (rl/policy_weights.h):
  // the actors without LibTorch, for the Python binding.
  Status Save(const std::string& path) const;
  // The policy file alone.
  Status SavePolicyFile(const std::string& path) const;
  // Loads a checkpoint written by Save for the same algo and shape.
  Status Load(const std::string& path);
  // The algorithm a checkpoint was written by.
  static Status CheckpointAlgo(const std::string& path, std::string* algo);

  // Actor parameters of agent m by name, and their import (exact names and
  // shapes required).
  std::vector<std::pair<std::string, torch::Tensor>> ActorParameters(
      int m) const;
  Status SetActorParameters(
      int m, const std::vector<std::pair<std::string, torch::Tensor>>& p);

 private:
  Learner(const TrainOptions& o, const AlgoSpec& spec, const env::EnvParams& p,
          uint64_t seed, const ActorOptions& actor);
  std::vector<int> UpdateOrder() const;
  // The phases of Update: 1. the critic's values, the GAE targets and the
  // advantages; 2. the actors (in UpdateOrder, PPO or trust region); 3.
  // the critic's epochs (returns the mean loss).
  struct Targets;
  Targets ComputeTargets(const RolloutBatch& b);
  void UpdateActors(const RolloutBatch& b, const Targets& t, UpdateStats* st);
  double UpdateCritic(const Targets& t);

  TrainOptions options_;
  AlgoSpec spec_;
  uint64_t seed_;
  int M_, N_, D_;
  std::vector<Actor> actors_;
  Critic critic_{nullptr};
  ValueNorm value_norm_{nullptr};
  std::unique_ptr<torch::optim::Adam> critic_opt_;
  std::vector<std::unique_ptr<torch::optim::Adam>> actor_opts_;  // ippo only
  // Imitation's optimisers (no part of a checkpoint: imitation ends before
  // the first iteration).
  std::vector<std::unique_ptr<torch::optim::Adam>> imitation_opts_;
  int64_t iteration_ = 0;
  int64_t version_ = 0;
  std::vector<bool> frozen_;
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_LEARNER_H_
