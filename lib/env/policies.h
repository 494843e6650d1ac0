// Built-in policies that need no learning: the floors every learner must
// beat. `random` draws a uniformly random feasible action; `nearest` pairs
// each free GU with the closest UAV that may still take it and flies toward
// its GUs' centroid at the lowest altitude, with even power and bandwidth;
// `greedy` flies the same way, but every agent except the last takes only the
// fewest GUs its mask allows (its nearest), leaving the rest to the last;
// `greedy-search` pairs as greedy and picks each step's velocity and options
// by a one-step grid search of the reward (slower; a stronger reference);
// `greedy-search:POWER,BANDWIDTH` (each even or distance) searches only
// the flight, with those options, e.g. greedy-search:even,even, the best
// one-step flight under even shares.
// Both draw only from the counter-based generator (purpose kPolicy), so a
// rollout is a pure function of the seed.
// Thread safety: Decide is const and may be called concurrently.
#ifndef GAMATR_ENV_POLICIES_H_
#define GAMATR_ENV_POLICIES_H_

#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/env.h"

namespace gamatr::env {

class Policy {
 public:
  virtual ~Policy() = default;
  // Chooses `agent`'s pairing (N bytes of 0/1, satisfying `mask`) and the
  // rest of its action for env e's current step.
  virtual void Decide(const BatchEnv& env, int e, int agent,
                      const PairingMask& mask, uint8_t* pairing,
                      AgentAction* action) const = 0;
  // The rest of `agent`'s action in env e (velocity and options, leaving
  // `action->agent` set) for a pairing already chosen, as Decide would fly
  // with it: the base a residual actor adds its output to (rl/policy.h).
  // False if the policy has no such action (random draws its velocity).
  virtual bool Complete(const BatchEnv& env, int e, int agent,
                        const uint8_t* pairing, AgentAction* action) const {
    (void)env, (void)e, (void)agent, (void)pairing, (void)action;
    return false;
  }
  // True if Complete flies the options already in `action` (and keeps
  // them) instead of choosing its own.
  virtual bool FliesGivenOptions() const { return false; }
};

// "random", "nearest", "greedy", "greedy-search", or
// "greedy-search:POWER,BANDWIDTH".
Status MakeBuiltinPolicy(const std::string& name, std::unique_ptr<Policy>* out);

// A built-in policy with a deterministic Complete (every one but random),
// to serve as a residual actor's base, or "greedy-search:own": the flight
// search of greedy-search under the options the caller put in the action
// (random's and mixed's searched as even's and distance's: their draws
// are the step's). The error names the policy and lists the ones allowed,
// without a field name (the caller adds it).
Status MakeResidualBase(const std::string& name, std::unique_ptr<Policy>* out);

// Result of RunRollout: per-agent mean episode reward (sum of r_m over an
// episode, averaged over episodes) and the number of UAV-steps taken.
struct RolloutResult {
  std::vector<double> mean_episode_reward;
  std::vector<double> mean_rate_mbps;   // per agent, mean over all steps
  std::vector<double> mean_paired_gus;  // per agent, GUs paired per step
  int64_t episodes = 0;
  int64_t uav_steps = 0;
};

// Runs `episodes` whole episodes with every agent in this process, spread
// over `num_envs` envs (episode i runs in env i % num_envs as its episode
// number i / num_envs).
Status RunRollout(const EnvParams& params, uint64_t seed, const Policy& policy,
                  int episodes, int num_envs, RolloutResult* out);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_POLICIES_H_
