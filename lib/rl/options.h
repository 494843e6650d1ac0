// TrainOptions: the learner's hyper-parameters with HARL's HATRPO / MAPPO
// defaults, parsed from the `train` section of a config file and --set
// overrides; Validate() names the first bad field.
// Thread safety: plain value type.
#ifndef GAMATR_RL_OPTIONS_H_
#define GAMATR_RL_OPTIONS_H_

#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "rl/critic.h"
#include "rl/policy.h"
#include "rl/rollout.h"
#include "rl/trust_region.h"

namespace gamatr::msg {
class ActorShape;
}

namespace gamatr::rl {

// How the actors are updated.
enum class UpdateKind {
  kPpo,           // ippo: PPO-clip per agent
  kSimultaneous,  // matr: trust region, all agents against the same old policy
  kSequential,    // hatrpo & co: trust region in a random agent order with the
                  // compounding factor of the agents updated before
};

struct AlgoSpec {
  UpdateKind update;
  CriticKind critic;
};
// ippo, matr, hatrpo, graph-matr, attention-matr, ga-matr.
Status LookupAlgo(const std::string& name, AlgoSpec* out);
std::vector<std::string> AlgoNames();

struct TrainOptions {
  std::string algo = "ga-matr";
  int envs = kDefaultEnvs;  // K environments stepped together
  // Steps of every env per iteration, capped at T_max; 0: T_max (one whole
  // episode per env). Must divide T_max. Envs keep their state across
  // iterations, so an episode spans T_max / rollout_steps iterations; the
  // value is bootstrapped at every cut as at the time limit. The default
  // (rl/rollout.h) and the KL bound 0.02 (TrustRegionOptions): the sweeps
  // in docs/benchmarks.md.
  int rollout_steps = kDefaultRolloutSteps;
  int threads = 1;         // torch intra-op threads
  int actor_hidden = 128;  // actor MLP [h, h]
  // A turn's envs are acted on in up to turn_groups groups of at least
  // turn_group_min envs (rl/policy.h: TurnGroupCount); part of the run
  // config, since a group's shape sets the actions' rounding.
  int turn_groups = kDefaultTurnGroups;
  int turn_group_min = kDefaultTurnGroupMin;
  // The pairing head gains a term shared over GUs: one linear map of each
  // GU's observation block added to its logit (rl/actor.h).
  bool pair_shared = false;
  // The velocity mean gains a term pooled over GUs: a linear map of an
  // attention-weighted mean of the GU observation blocks (rl/actor.h), so
  // flying to the centroid of the GUs a UAV serves is a few weights.
  bool vel_pool = false;
  // The velocity and option heads gain a term through a hidden layer of
  // this width shared over the GU blocks, pooled by the mean (rl/actor.h,
  // PolicyNetOptions::gu_set); 0: none.
  int gu_set = 0;
  // The velocity's initial standard deviation, in action units (the actor's
  // learned log-std starts at its log): HARL's 0.5 by default. With
  // imitate, the imitating actor acts at this std, as the log-std is not
  // fitted.
  double init_vel_std = 0.5;
  int critic_hidden = 128;
  int embed = 64;           // GAT / attention width
  bool critic_gru = false;  // GRU over node states across steps
  // The discount. SPEC section 3 follows HATRPO's 0.99; here 0.5, as the
  // rates are those after the move, so an action pays on the same step's
  // reward, and at 0.5 every algorithm's last mover gains 2.2-75.8 points
  // of greedy-search's in the paper's grid (five seeds at each discount;
  // docs/benchmarks.md, "The paper's grid"). --set train.gamma=0.99 gives
  // SPEC's.
  double gamma = 0.5;
  double gae_lambda = 0.95;
  bool adv_norm = true;
  bool value_norm = true;
  double critic_lr = 5e-4;
  // Critic epochs per update. Each shuffles the batch (rows, or env columns
  // with critic_gru) and takes one optimiser step per minibatch of 1 /
  // critic_minibatches of it; critic_minibatches 1: one step on the whole
  // batch, unshuffled. 1 x 5: five steps at a fifth of the passes of 5 x 1
  // (the update benchmark and the paired learning runs in
  // bench/results/history/update-critic-minibatches-2026-12-18.md).
  int critic_epochs = 1;
  int critic_minibatches = 5;
  double huber_delta = 10.0;
  double value_clip = 0.2;
  double max_grad_norm = 10.0;
  // Trust region (matr, hatrpo, graph-matr, attention-matr, ga-matr): the
  // defaults of TrustRegionOptions (rl/trust_region.h), which documents
  // each.
  std::string trust_region = "kl";  // "kl" (constrained) or "penalty"
  double kl_threshold = TrustRegionOptions().kl_threshold;
  int cg_iters = TrustRegionOptions().cg_iters;
  double cg_damping = TrustRegionOptions().cg_damping;
  double ls_coef = TrustRegionOptions().ls_coef;
  int ls_steps = TrustRegionOptions().ls_steps;
  double accept_ratio = TrustRegionOptions().accept_ratio;
  double ls_kl_rescale = TrustRegionOptions().ls_kl_rescale;
  // With fisher_every > 1: the step size from the whole batch's curvature
  // along the conjugate gradient's direction (one forward-mode pass over
  // the batch); false: from the subsample's Fisher, the line search
  // correcting it.
  bool step_curvature = true;
  // The Fisher-vector products of the conjugate gradient use every
  // fisher_every-th sample (1: all). The line search still checks the KL
  // bound on the whole batch. 5: the update benchmark and learning runs in
  // bench/results/history/update-gauss-newton-2026-12-18.md.
  int fisher_every = 5;
  // Samples (rows of the T x E batch) per chunk in the passes of the
  // update: critic_chunk for the critic's value pass and epochs, actor_chunk
  // for the actors' old-policy pass, surrogate gradient, line search and
  // PPO epochs. Gradients are summed over the chunks of a pass, so a chunk
  // changes only the rounding, and memory is bounded by one chunk's graph
  // instead of the batch's. 0: the whole batch at once. With critic_gru the
  // critic's chunks are whole env columns (max(1, critic_chunk / T) envs).
  // The Fisher-vector products' graph (every fisher_every-th sample) is not
  // chunked. A critic sample is M views of M + N nodes, an actor sample one
  // observation, hence the two sizes. 512 and 4096: the update and memory
  // benchmarks in docs/benchmarks.md and bench/results/history/.
  int critic_chunk = 512;
  int actor_chunk = 4096;
  // PPO (ippo).
  double actor_lr = 5e-4;
  int ppo_epochs = 5;
  double ppo_clip = 0.2;
  double entropy_coef = 0.01;
  // Imitation before the first iteration (rl/imitation.h): with imitate a
  // built-in policy's name (random, nearest, greedy, greedy-search), the
  // actors are first fitted to that policy's play on imitate_iterations
  // windows of the run's shape (envs x rollout_steps, env ids of their own,
  // so no training world is an imitation world), imitate_epochs Adam steps
  // at imitate_lr per window, and the critic to its returns. "" (default):
  // the actors start from their initialisation, as in the paper.
  std::string imitate;
  int imitate_iterations = 250;
  int imitate_epochs = 4;
  double imitate_lr = 1e-3;
  // A residual actor (PolicyNetOptions::residual, rl/policy.h EnvActionOf):
  // a built-in policy with a deterministic action (nearest, greedy,
  // greedy-search, greedy-search:POWER,BANDWIDTH) whose velocity every
  // agent's actor adds to, and whose options its option heads count from.
  // The base acts on the pairing the actor drew. "" (default): the actor
  // acts alone, as in the paper.
  std::string residual;
  // Staggered episodes (NetRollout::Options::stagger): env e of the
  // in-process trainer starts its first episode StaggerOffset(e, envs)
  // steps in, so each batch mixes every phase of the episode (at 40 x 10
  // without it, all 40 envs are at the same 10 steps). false (default):
  // every env at the same step, as the process set runs (the learner
  // service refuses true).
  bool stagger = false;

  Status Validate() const;
};

// The effective rollout length for episodes of `T_max` steps, and its check
// against them (rl/rollout.h).
inline int RolloutSteps(const TrainOptions& o, int T_max) {
  return RolloutSteps(o.rollout_steps, T_max);
}
inline Status CheckRolloutSteps(const TrainOptions& o, int T_max) {
  return CheckRolloutSteps(o.rollout_steps, T_max);
}

// The actor's shape these options choose (each field from the option of
// its name): the learner builds its actors from it and the run config
// carries it to the sims (rl/actor_shape.h).
msg::ActorShape ActorShapeOf(const TrainOptions& o);

Status ApplyTrainOverride(const std::string& key, const std::string& value,
                          TrainOptions* o);
Status ApplyTrainOverrides(const std::map<std::string, std::string>& kv,
                           TrainOptions* o);
std::string DescribeTrainOptions(const TrainOptions& o);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_OPTIONS_H_
