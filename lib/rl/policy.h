// Acting: one agent's actor sampled for K environments at once, with every
// random draw from the counter-based generator keyed by (seed, env id,
// episode, step, agent, purpose kLearner). The same inputs give the same
// actions in any process.
// Acting needs no LibTorch: the policy is a PolicyNet (rl/policy_net.h).
// Thread safety: reads the net; callers serialise it with its updates.
#ifndef GAMATR_RL_POLICY_H_
#define GAMATR_RL_POLICY_H_

#include <cstdint>
#include <vector>

#include "common/status.h"
#include "env/env.h"
#include "rl/batch.h"
#include "rl/policy_net.h"

namespace gamatr::rl {

struct ActRequest {
  int K = 0;
  int agent = 0;
  uint64_t seed = 0;
  const float* obs = nullptr;          // K x D
  const uint8_t* allowed = nullptr;    // K x N
  const int* count_lo = nullptr;       // K
  const int* count_hi = nullptr;       // K
  const uint32_t* env_ids = nullptr;   // K
  const uint32_t* episodes = nullptr;  // K
  const int* steps = nullptr;          // K
  bool deterministic = false;          // modes instead of samples
};

struct ActResult {
  std::vector<float> vel;         // K x 3, unclipped sample
  std::vector<uint8_t> pairing;   // K x N
  std::vector<int8_t> power;      // K, 0..3
  std::vector<int8_t> bandwidth;  // K, 0..3
  std::vector<float> logp;        // K, joint log-probability
};

void Act(const PolicyNet& net, const ActRequest& req, ActResult* out);

// Row i of `res` (drawn for `agent` in env e of `env`) as the env action it
// plays: the net's velocity and options (1..4) as they are, or with a
// residual base (PolicyNetOptions::residual) added to that base's action
// for the row's pairing. Every rollout path turns a draw into an action
// here.
void EnvActionOf(const PolicyNet& net, const env::BatchEnv& env, int e,
                 int agent, const ActResult& res, size_t i, int N,
                 env::AgentAction* act);

// One agent's inputs in some envs of a BatchEnv, and its sampled actions.
struct EnvActs {
  std::vector<float> obs;        // n x D, the observations acted on
  std::vector<uint8_t> allowed;  // n x N, the pairing masks
  std::vector<int> count_lo, count_hi;
  std::vector<int> steps;  // the acting counters' fields, per env
  std::vector<uint32_t> env_ids, episodes;
  ActResult result;
};

// Observes `agent` in `envs` (it must be next in each env's pairing order),
// builds the masks and counters, and samples its actions with Act (or takes
// the modes of its distribution if `deterministic`).
Status ActInEnvs(const PolicyNet& net, const env::BatchEnv& env,
                 const std::vector<int>& envs, int agent, uint64_t seed,
                 EnvActs* out, bool deterministic = false);

// Where one agent's turn is recorded: rows StepIndex(t, e, slot) of `batch`
// for every env e of the turn, and e's action at actions[e * stride + slot].
// The in-process source records all agents (slot = agent, stride = M); a
// sim records its own agent in a chunk of M = 1 (slot 0, stride 1).
struct TurnRecord {
  RolloutBatch* batch = nullptr;
  int t = 0;
  int slot = 0;
  env::AgentAction* actions = nullptr;
  int stride = 1;
  bool deterministic = false;  // act on the modes (evaluation), not samples
};

// A turn's envs are acted on in groups: a sim broadcasts each group's
// pairings as soon as they are drawn, so the next agent's sim acts on the
// first group while this one draws the next. A group's actions depend on
// which envs it holds (the actor's matrix products round by batch shape),
// so every rollout path groups a turn's envs alike, by this rule: G groups
// for n envs, at most `groups` and none of fewer than `min_envs` (one
// group if n < 2 min_envs); group g holds envs [n g / G, n (g + 1) / G) of
// the turn's list. The defaults (TrainOptions::turn_groups and
// turn_group_min) come from bench/distributed.sh.
constexpr int kDefaultTurnGroups = 2;
constexpr int kDefaultTurnGroupMin = 32;
int TurnGroupCount(int n, int groups, int min_envs);
// Group g of G of a turn's envs, by the rule above, into *group.
void TurnGroup(const std::vector<int>& envs, int g, int G,
               std::vector<int>* group);

// One agent's turn at its position of the pairing order in `envs`: acts
// (ActInEnvs), records the observation, mask, action and log-probability,
// submits the pairing to each env and fills the env action. The drawn
// pairings stay in acts->result.pairing (n x N, in the order of `envs`).
// Every rollout path (in-process and distributed) steps through this.
Status TakeTurn(const PolicyNet& net, env::BatchEnv& env,
                const std::vector<int>& envs, int agent, uint64_t seed,
                const TurnRecord& record, EnvActs* acts);

}  // namespace gamatr::rl

#endif  // GAMATR_RL_POLICY_H_
