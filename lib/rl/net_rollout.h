// NetRollout: K envs of the environment library stepped with one acting
// PolicyNet per agent (or a built-in policy), windows of iterations as the
// learner schedules them, into RolloutBatches. No LibTorch: the in-process
// trainer (rl/source.h InProcessSource) refreshes the nets from its actors
// and collects through it, and so does the Python binding's evaluation
// (python/gamatr_module.cc), so both give the same batches bit for bit.
// Thread safety: not thread-safe.
#ifndef GAMATR_RL_NET_ROLLOUT_H_
#define GAMATR_RL_NET_ROLLOUT_H_

#include <memory>
#include <vector>

#include "common/status.h"
#include "env/env.h"
#include "env/policies.h"
#include "rl/batch.h"
#include "rl/policy.h"
#include "rl/policy_net.h"

namespace gamatr::rl {

// The part of the episode schedule that one iteration collects when every
// env steps `rollout_steps` (a divisor of T_max) per iteration: steps
// [first_step, first_step + steps) of episode number `episode`.
struct RolloutWindow {
  uint32_t episode = 0;
  int first_step = 0;
  int steps = 0;
  int episode_length = 0;  // T_max
  bool ends_episode() const { return first_step + steps == episode_length; }
};
RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max);

// A staggered schedule (NetRollout::Options::stagger) runs env e of K this
// many steps ahead: a multiple of the rollout length r (a divisor of T_max)
// spread evenly over one episode, r * floor(e * (T_max / r) / K), so every
// window still lies inside one episode of each env. Env 0's offset is 0.
int64_t StaggerOffset(int e, int K, int rollout_steps, int T_max);
// The window of iteration `iteration` of a schedule `offset` steps ahead:
// WindowOf with offset 0.
RolloutWindow WindowOf(int64_t iteration, int rollout_steps, int T_max,
                       int64_t offset);

// Env 0 after one step: where everyone is and who serves whom.
struct TraceStep {
  int step = 0;                 // the step's index in its episode
  std::vector<double> uav_pos;  // M x 3 (x, y, z), after the move
  std::vector<double> gu_pos;   // N x 2 (x, y), after the move
  std::vector<int> gu_uav;      // N: the UAV (0-based) paired at the step
};

// Every agent of a step acts in the pairing order; one net call covers all
// envs where that agent is at that position (in groups, rl/policy.h). An
// agent may instead play a built-in policy (a frozen opponent of a
// best-response run); its rows of the batch then hold its actions with
// log-probability 0. Envs keep their state from one window to the next; an
// env that is not where the window begins (the first call of a resumed
// run) starts the window on a fresh world (BatchEnv::ResetAt).
class NetRollout {
 public:
  struct Options {
    env::EnvParams params;
    uint64_t seed = 0;          // the run's seed (world and action draws)
    int num_envs = 1;           // K
    uint32_t first_env_id = 0;  // env ids first_env_id .. + K - 1
    int rollout_steps = 0;      // steps per window; 0: T_max; divides T_max
    // A turn's envs in groups (rl/policy.h: TurnGroupCount).
    int turn_groups = kDefaultTurnGroups;
    int turn_group_min = kDefaultTurnGroupMin;
    // Per agent: a built-in policy it plays instead of its net, or null.
    // Empty: every agent plays its net. Not owned; must outlive the rollout.
    std::vector<const env::Policy*> builtin;
    // If set, every step of env 0 is appended here. Not owned.
    std::vector<TraceStep>* trace = nullptr;
    // Nets play the modes of their distributions (evaluation) instead of
    // samples.
    bool deterministic = false;
    // Env e runs StaggerOffset(e, K) steps ahead of the iteration's window:
    // its first episode starts that far in, on a fresh world
    // (BatchEnv::ResetAt), so a batch holds steps of every phase of the
    // episode instead of the same steps of all K. false: every env in the
    // window WindowOf(iteration).
    bool stagger = false;
  };
  static Status Create(const Options& options,
                       std::unique_ptr<NetRollout>* out);
  // The batch of iteration `iteration` with policy `version`, agent a
  // acting with nets[a] (ignored for an agent with a built-in policy).
  Status Collect(int64_t iteration, int64_t version,
                 const std::vector<PolicyNet>& nets, RolloutBatch* out);
  // The window env e (0-based, < K) steps in iteration `iteration`.
  RolloutWindow Window(int64_t iteration, int e) const;
  const Options& options() const { return opt_; }

 private:
  NetRollout(const Options& o, std::unique_ptr<env::BatchEnv> env);
  // Agent a at this position in `envs` plays its built-in policy.
  Status ActBuiltin(int a, const std::vector<int>& envs, int t, RolloutBatch* b,
                    std::vector<env::AgentAction>* actions);
  // Appends env 0's state after step `step` to opt_.trace.
  void RecordTrace(int step);

  Options opt_;
  std::unique_ptr<env::BatchEnv> env_;
  bool primed_ = false;  // envs hold a world of this rollout's schedule
};

}  // namespace gamatr::rl

#endif  // GAMATR_RL_NET_ROLLOUT_H_
