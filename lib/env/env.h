// BatchEnv: K independent worlds of SPEC sections 1-2 stepped together.
//
// One step of one env follows the sequential protocol:
//   1. for k in 0..M-1: agent a = Order(e)[k] reads Mask(e, a) and
//      Observe(e, a, obs), decides, and its pairing is recorded with
//      SubmitPairing (local agent) or ApplyBroadcast (an agent simulated
//      elsewhere, from its broadcast);
//   2. Advance(e, actions of the local agents) moves the local UAVs and all
//      GUs and computes the local agents' rewards.
// After T_max steps Done(e) is true; the caller may Observe the final state
// (for bootstrapping) and then calls Reset(e, next episode).
//
// An instance may hold every agent (one process) or only some of them (one
// process per agent, fed the others' broadcasts). Observations are built only
// from what broadcasts carry, GU motion and every random draw come from the
// counter-based generator, so all layouts compute bit-identical values.
// Buffers are allocated once at construction; stepping allocates nothing.
//
// Thread safety: not thread-safe; distinct instances are independent.
#ifndef GAMATR_ENV_ENV_H_
#define GAMATR_ENV_ENV_H_

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "env/channel.h"
#include "env/pairing.h"
#include "env/params.h"

namespace gamatr::env {

// Observation layout of agent m (floats, all about [-1, 1]):
//   [own_pos, +4)          own x / a, y / a, (z - z_mid) / z_half,
//                          tanh((z - z_min) / r)
//   [gu_base, +6 N)        per GU n: (x_n - x_m) / 2a, (y_n - y_m) / 2a,
//                          free (1 if no earlier agent took it this step),
//                          mine (1 if m paired it at the previous step),
//                          tanh((x_n - x_m) / r), tanh((y_n - y_m) / r),
//                          with params.obs_margin a seventh field,
//                          margin: tanh((d_later - d_m) / r), d_m the
//                          distance from m to GU n (3-D, the GU on the
//                          ground), d_later the least such distance from
//                          the UAVs after m in this step's order, at their
//                          last broadcast positions; 1 for the last agent;
//                          with params.obs_log_distance one more field
//                          (seventh or eighth): log(d_m / r) / 2
//   [other_base, +(4+N)(M-1))  per other agent j (index order, m skipped):
//                          x / a, y / a, (z - z_mid) / z_half of its last
//                          broadcast, fresh (1 if broadcast this step),
//                          then N bits of that broadcast's pairing
//   [time]                 t / T_max
//   [order]                order position / max(1, M - 1)
// a = area_half_m; z_mid, z_half: centre and half-range of [z_min, z_max];
// r = v_uav_max * decision_interval_s, the farthest a UAV flies along an
// axis in one step. The area-scaled fields locate far GUs; the tanh fields
// resolve the last few metres, where the rate changes fastest (a GU 16 m
// off is 0.08 in area units and 0.67 in reach units).
struct ObsLayout {
  int M = 0;
  int N = 0;
  int own_pos = 0;
  static constexpr int kOwnDim = 4;
  int gu_base = kOwnDim;
  int gu_stride = 6;
  // Fields of a GU's block, from gu_base + n * gu_stride.
  static constexpr int kGuRelX = 0, kGuRelY = 1, kGuFree = 2, kGuMine = 3,
                       kGuNearX = 4, kGuNearY = 5;
  static constexpr int kGuMargin = 6;  // present with has_margin()
  bool margin = false;
  bool has_margin() const { return margin; }
  // The log-distance field's index in a block (obs_log_distance), or -1.
  int gu_log_distance = -1;
  int other_base = 0;
  int other_stride = 0;
  int time = 0;
  int order = 0;
  int dim = 0;
};
ObsLayout MakeObsLayout(int M, int N, bool margin = false,
                        bool log_distance = false);
// The layout of params' observation: M, N, obs_margin, obs_log_distance.
ObsLayout MakeObsLayout(const EnvParams& params);
// = 4 + 6 N + (M - 1)(4 + N) + 2, plus N for each of the margin and the
// log-distance fields
int ObservationDim(int M, int N, bool margin = false,
                   bool log_distance = false);
int ObservationDim(const EnvParams& params);

// The non-pairing part of an agent's action.
struct AgentAction {
  int agent = 0;
  double velocity[3] = {0, 0, 0};  // each clipped to [-1, 1], x v_uav_max
  int power_option = 2;            // 1..4
  int bandwidth_option = 2;        // 1..4
};

// What Advance computed for one local agent.
struct AgentStep {
  // params.reward = paper: mean - lambda * std of its own GUs, Mbit/s.
  // system: the same over all N GUs, for every agent, when the instance
  // holds all M agents; an instance holding only some cannot see the other
  // UAVs' rates and keeps each agent's own (paper) value: the learner
  // computes the system reward from every agent's parts
  // (rl::ApplySystemReward).
  double reward = 0;
  double mean_mbps = 0;
  double std_mbps = 0;
  int num_paired = 0;
};

class BatchEnv {
 public:
  struct Options {
    EnvParams params;
    uint64_t seed = 0;
    uint32_t first_env_id = 0;  // env ids first_env_id .. + num_envs - 1
    int num_envs = 1;           // K
  };

  // Validates options (params included) and builds the instance, every env
  // reset to episode 0.
  static Status Create(const Options& options, std::unique_ptr<BatchEnv>* out);

  const EnvParams& params() const { return p_; }
  const ObsLayout& layout() const { return layout_; }
  int num_envs() const { return num_envs_; }
  uint64_t seed() const { return seed_; }
  uint32_t env_id(int e) const { return first_env_id_ + e; }

  // Starts `episode` in env e: UAVs and GUs at counter-derived positions.
  void Reset(int e, uint32_t episode);
  // Reset, then sets the step counter to `first_step` (in [0, T_max)): a
  // fresh world that ends at T_max like the episode it stands in for, e.g.
  // when a rollout cut mid-episode cannot be continued (a resumed run, a
  // re-formed worker group).
  Status ResetAt(int e, uint32_t episode, int first_step);

  uint32_t episode(int e) const { return st_[e].episode; }
  int step(int e) const { return st_[e].step; }
  bool Done(int e) const { return st_[e].step >= p_.T_max; }

  // The pairing order of the current step (agent at each position) and its
  // inverse; fixed 0..M-1 unless params.random_order.
  const int* Order(int e) const { return st_[e].order.data(); }
  int OrderPosition(int e, int agent) const { return st_[e].order_pos[agent]; }
  // The agent whose pairing is due next, or -1 once all M are in.
  int NextAgent(int e) const;

  // Mask of `agent`, which must be the next in order. `allowed` of `mask`
  // must point to N bytes.
  Status Mask(int e, int agent, PairingMask* mask) const;

  // Observation of `agent` now (see ObsLayout); `out` holds layout().dim.
  void Observe(int e, int agent, float* out) const;

  // Records the pairing broadcast of `agent` (N bytes of 0/1) at position
  // `pos`. The agent must be next in order and the pairing must satisfy its
  // mask; otherwise an error and nothing changes.
  Status ApplyBroadcast(int e, int agent, const uint8_t* pairing,
                        const double* pos);
  // ApplyBroadcast with the agent's own current position (a local agent).
  Status SubmitPairing(int e, int agent, const uint8_t* pairing);

  // Ends the step once all M pairings are in: moves the UAVs of `actions`
  // (the local agents; each at most once), moves every GU, computes the
  // local agents' rewards, and opens the next step.
  Status Advance(int e, const AgentAction* actions, int count);

  // Results of the last Advance for `agent` (zeros if it was not local).
  const AgentStep& LastStep(int e, int agent) const {
    return st_[e].result[agent];
  }
  // Rate (Mbit/s) of every GU at the last Advance; 0 for GUs of non-local
  // agents.
  const double* LastGuRates(int e) const { return st_[e].gu_rate.data(); }
  // Pairing of `agent` at the last completed step (N bytes).
  const uint8_t* LastPairing(int e, int agent) const {
    return &st_[e].last_pairing[static_cast<size_t>(agent) * p_.N];
  }
  // Pairing broadcast at the current step (valid once it was applied).
  const uint8_t* CurrentPairing(int e, int agent) const {
    return &st_[e].cur_pairing[static_cast<size_t>(agent) * p_.N];
  }

  // Positions: a UAV's x, y, z (true for local agents, last broadcast for the
  // others) and a GU's x, y.
  const double* UavPos(int e, int agent) const {
    return &st_[e].uav_pos[3 * agent];
  }
  std::array<double, 2> GuPos(int e, int n) const {
    return {st_[e].gu_x[n], st_[e].gu_y[n]};
  }
  // Every GU's x (N doubles) and y, structure-of-arrays.
  const double* GuX(int e) const { return st_[e].gu_x.data(); }
  const double* GuY(int e) const { return st_[e].gu_y.data(); }

 private:
  struct EnvState {
    uint32_t episode = 0;
    int step = 0;
    int num_bcast = 0;
    std::vector<double> uav_pos;        // M x 3
    std::vector<double> gu_x, gu_y;     // N each
    std::vector<int> order;             // M
    std::vector<int> order_pos;         // M
    std::vector<uint8_t> taken;         // N, this step
    std::vector<uint8_t> cur_pairing;   // M x N, this step's broadcasts
    std::vector<double> cur_pos;        // M x 3
    std::vector<uint8_t> last_pairing;  // M x N, previous step's broadcasts
    // The same two as 0.0f / 1.0f, converted once per broadcast for the
    // observations (M - 1 of them read each agent's pairing).
    std::vector<float> cur_pairing_f, last_pairing_f;
    std::vector<double> last_pos;   // M x 3
    std::vector<AgentStep> result;  // M
    std::vector<double> gu_rate;    // N
  };

  BatchEnv(const Options& o);
  // OK if `agent` is in range and next in env e's pairing order.
  Status CheckTurn(int e, int agent) const;
  // CheckTurn's test without the message: the hot paths call CheckTurn
  // only when this is false.
  bool IsTurn(int e, int agent) const {
    const EnvState& s = st_[e];
    return agent >= 0 && agent < p_.M && s.num_bcast < p_.M &&
           s.order[s.num_bcast] == agent;
  }
  void DrawOrder(int e);
  void OpenStep(int e);

  EnvParams p_;
  ChannelConsts consts_;
  ObsLayout layout_;
  uint64_t seed_;
  uint32_t first_env_id_;
  int num_envs_;
  std::vector<EnvState> st_;
  // Scratch for Advance.
  std::vector<double> gu_xy_, u_p_, u_b_, share_p_, share_b_, work_, rates_;
  std::vector<double> b_hz_, log2_arg_;  // every UAV's GUs, one after another
  std::vector<int> idx_;                 // the GU of each of those
  std::vector<int> paired_;              // GUs per action
  std::vector<int> owner_;               // 1 + the action pairing each GU
  std::vector<int> slot_;                // next place of each action's GUs
  std::vector<uint8_t> moved_;
  std::vector<double> sin_, cos_;           // GU headings
  std::vector<double> sys_mean_, sys_std_;  // system reward: per-UAV parts
  std::vector<int> sys_count_;
};

}  // namespace gamatr::env

#endif  // GAMATR_ENV_ENV_H_
