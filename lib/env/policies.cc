#include "env/policies.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "env/channel.h"
#include "env/fast_math.h"
#include "env/rng.h"

namespace gamatr::env {
namespace {

Counter PolicyCounter(const BatchEnv& env, int e, int agent) {
  Counter c;
  c.env = env.env_id(e);
  c.episode = env.episode(e);
  c.step = static_cast<uint32_t>(env.step(e));
  c.entity = static_cast<uint32_t>(agent);
  c.purpose = Purpose::kPolicy;
  return c;
}

// Flies `agent` toward the centroid of the GUs in `pairing` at the lowest
// altitude, with even power and bandwidth (the nearest and greedy policies).
void FlyToCentroid(const BatchEnv& env, int e, int agent,
                   const uint8_t* pairing, AgentAction* action) {
  const EnvParams& p = env.params();
  const double* me = env.UavPos(e, agent);
  double cx = 0, cy = 0;
  int s = 0;
  for (int n = 0; n < p.N; ++n) {
    if (!pairing[n]) continue;
    cx += env.GuPos(e, n)[0];
    cy += env.GuPos(e, n)[1];
    ++s;
  }
  if (s > 0) {
    cx /= s;
    cy /= s;
  } else {  // nobody to serve: hover where it is
    cx = me[0];
    cy = me[1];
  }
  double reach = p.v_uav_max * p.decision_interval_s;
  auto toward = [&](double target, double cur) {
    return reach > 0 ? std::clamp((target - cur) / reach, -1.0, 1.0) : 0.0;
  };
  action->agent = agent;
  action->velocity[0] = toward(cx, me[0]);
  action->velocity[1] = toward(cy, me[1]);
  action->velocity[2] = toward(p.z_min_m, me[2]);
  action->power_option = static_cast<int>(AllocOption::kEven);
  action->bandwidth_option = static_cast<int>(AllocOption::kEven);
}

class RandomPolicy : public Policy {
 public:
  void Decide(const BatchEnv& env, int e, int agent, const PairingMask& mask,
              uint8_t* pairing, AgentAction* action) const override {
    const int N = env.params().N;
    CounterStream rs(env.seed(), PolicyCounter(env, e, agent));
    int span = mask.max_count - mask.min_count + 1;
    int count =
        mask.min_count + std::min(span - 1, static_cast<int>(rs.Next() * span));
    int free_idx[1024];
    std::vector<int> heap;
    int* fi = free_idx;
    if (N > 1024) {
      heap.resize(N);
      fi = heap.data();
    }
    int nf = 0;
    for (int n = 0; n < N; ++n) {
      pairing[n] = 0;
      if (mask.allowed[n]) fi[nf++] = n;
    }
    for (int k = 0; k < count; ++k) {  // partial Fisher-Yates
      int j = k + std::min(nf - k - 1, static_cast<int>(rs.Next() * (nf - k)));
      std::swap(fi[k], fi[j]);
      pairing[fi[k]] = 1;
    }
    action->agent = agent;
    for (double& v : action->velocity) v = 2.0 * rs.Next() - 1.0;
    action->power_option = 1 + std::min(3, static_cast<int>(rs.Next() * 4));
    action->bandwidth_option = 1 + std::min(3, static_cast<int>(rs.Next() * 4));
  }
};

class NearestPolicy : public Policy {
 public:
  void Decide(const BatchEnv& env, int e, int agent, const PairingMask& mask,
              uint8_t* pairing, AgentAction* action) const override {
    const EnvParams& p = env.params();
    const int N = p.N, M = p.M;
    const int pos = env.OrderPosition(e, agent);
    const int* order = env.Order(e);
    const double* me = env.UavPos(e, agent);
    auto dist2 = [&](const double* u, int n) {
      const auto g = env.GuPos(e, n);
      double dx = u[0] - g[0], dy = u[1] - g[1];
      return dx * dx + dy * dy + u[2] * u[2];
    };
    // margin[n] = (distance to the nearest later agent) - (distance to me):
    // positive where this agent is the closest that may still take GU n.
    std::vector<std::pair<double, int>> cand;
    cand.reserve(N);
    int count = 0;
    for (int n = 0; n < N; ++n) {
      pairing[n] = 0;
      if (!mask.allowed[n]) continue;
      double d_me = std::sqrt(dist2(me, n));
      double d_other = std::numeric_limits<double>::infinity();
      for (int k = pos + 1; k < M; ++k) {
        d_other =
            std::min(d_other, std::sqrt(dist2(env.UavPos(e, order[k]), n)));
      }
      double margin = d_other - d_me;
      cand.emplace_back(-margin, n);
      if (margin >= 0 || mask.must_take_all()) {
        pairing[n] = 1;
        ++count;
      }
    }
    if (count < mask.min_count || count > mask.max_count) {
      // Take the GUs with the largest margin, as many as allowed.
      std::sort(cand.begin(), cand.end());
      int want = std::clamp(count, mask.min_count, mask.max_count);
      for (int n = 0; n < N; ++n) pairing[n] = 0;
      for (int k = 0; k < want; ++k) pairing[cand[k].second] = 1;
    }
    FlyToCentroid(env, e, agent, pairing, action);
  }
  bool Complete(const BatchEnv& env, int e, int agent, const uint8_t* pairing,
                AgentAction* action) const override {
    FlyToCentroid(env, e, agent, pairing, action);
    return true;
  }
};

// Every agent but the last takes as few GUs as its mask allows, the ones
// nearest to it; the last takes the rest. Under the std-regularised reward a
// single GU served from right above is worth far more than a share of many,
// so this is each earlier agent's best response: the reference point of the
// fixed-order game's equilibrium.
class GreedyPolicy : public Policy {
 public:
  // With `search`, the options the search may pick for power and for
  // bandwidth (even and distance for greedy-search).
  explicit GreedyPolicy(
      bool search,
      std::vector<AllocOption> power = {AllocOption::kEven,
                                        AllocOption::kDistance},
      std::vector<AllocOption> bandwidth = {AllocOption::kEven,
                                            AllocOption::kDistance})
      : search_(search),
        power_(std::move(power)),
        bandwidth_(std::move(bandwidth)) {}

  void Decide(const BatchEnv& env, int e, int agent, const PairingMask& mask,
              uint8_t* pairing, AgentAction* action) const override {
    const int N = env.params().N;
    const double* me = env.UavPos(e, agent);
    std::vector<std::pair<double, int>> cand;
    cand.reserve(N);
    for (int n = 0; n < N; ++n) {
      pairing[n] = 0;
      if (!mask.allowed[n]) continue;
      const auto g = env.GuPos(e, n);
      double dx = me[0] - g[0], dy = me[1] - g[1];
      cand.emplace_back(dx * dx + dy * dy, n);
    }
    std::sort(cand.begin(), cand.end());
    const int want =
        mask.must_take_all() ? static_cast<int>(cand.size()) : mask.min_count;
    for (int k = 0; k < want; ++k) pairing[cand[k].second] = 1;
    FlyToCentroid(env, e, agent, pairing, action);
    if (search_) SearchFlight(env, e, agent, pairing, action);
  }
  bool Complete(const BatchEnv& env, int e, int agent, const uint8_t* pairing,
                AgentAction* action) const override {
    FlyToCentroid(env, e, agent, pairing, action);
    if (search_) SearchFlight(env, e, agent, pairing, action);
    return true;
  }

 private:
  // One-step lookahead: over a 21 x 21 grid of horizontal velocities (z
  // toward z_min) and the allowed options for power and bandwidth, keeps
  // the choice whose reward at the GUs' current positions is highest (the
  // first of equals, in the order x, y, power, bandwidth). Per position the
  // distances and each option's shares are made once, and the log2 of the
  // rates of a row of positions (one x, every y) and every option pair
  // taken in one call; every value is UavRates' (the same expressions of
  // UavShareParts, RateArgs and FinishRates), so the choice is the one
  // UavRates per position and pair would make.
  void SearchFlight(const BatchEnv& env, int e, int agent,
                    const uint8_t* pairing, AgentAction* action) const {
    constexpr int kSide = 10, kRow = 2 * kSide + 1;
    const EnvParams& p = env.params();
    const double* me = env.UavPos(e, agent);
    std::vector<double> gxy;
    for (int n = 0; n < p.N; ++n) {
      if (!pairing[n]) continue;
      gxy.push_back(env.GuPos(e, n)[0]);
      gxy.push_back(env.GuPos(e, n)[1]);
    }
    const int s = static_cast<int>(gxy.size() / 2);
    if (s == 0) return;  // nobody to serve: FlyToCentroid's hover
    const ChannelConsts k(p);
    const int np = static_cast<int>(power_.size());
    const int nb = static_cast<int>(bandwidth_.size());
    const int pairs = np * nb;
    // d2; the power shares of each power option and the bandwidth shares of
    // each bandwidth option; per position of the row and option pair, the
    // bandwidths and log2 arguments (then their log2); one pair's rates.
    const int sets = std::max(np, nb);
    std::vector<double> d2(s), sp(np * s), sb(nb * s), spare(s);
    std::vector<double> b_hz(kRow * pairs * s), arg(kRow * pairs * s), rates(s);
    const double reach = p.v_uav_max * p.decision_interval_s;
    double best = -std::numeric_limits<double>::infinity();
    double z =
        std::clamp(me[2] + action->velocity[2] * reach, p.z_min_m, p.z_max_m);
    for (int ix = -kSide; ix <= kSide; ++ix) {
      for (int iy = -kSide; iy <= kSide; ++iy) {
        const double u[3] = {std::clamp(me[0] + ix * reach / kSide,
                                        -p.area_half_m, p.area_half_m),
                             std::clamp(me[1] + iy * reach / kSide,
                                        -p.area_half_m, p.area_half_m),
                             z};
        // The shares depend on one option each: power option i's from the
        // i-th call, bandwidth option j's from the j-th (the last option of
        // the shorter list repeated, its shares written to `spare`).
        for (int i = 0; i < sets; ++i) {
          double* out_p = i < np ? &sp[i * s] : spare.data();
          double* out_b = i < nb ? &sb[i * s] : spare.data();
          UavShareParts(p, u, gxy.data(), s, power_[std::min(i, np - 1)],
                        bandwidth_[std::min(i, nb - 1)], nullptr, nullptr,
                        d2.data(), out_p, out_b);
        }
        for (int i = 0; i < np; ++i)
          for (int j = 0; j < nb; ++j) {
            const int at = (((iy + kSide) * np + i) * nb + j) * s;
            RateArgs(p, k, s, d2.data(), &sp[i * s], &sb[j * s], &b_hz[at],
                     &arg[at]);
          }
      }
      Log2Doubles(arg.data(), kRow * pairs * s);
      for (int iy = -kSide; iy <= kSide; ++iy)
        for (int i = 0; i < np; ++i)
          for (int j = 0; j < nb; ++j) {
            const int at = (((iy + kSide) * np + i) * nb + j) * s;
            UavRatesResult r =
                FinishRates(p, s, &b_hz[at], &arg[at], rates.data());
            if (r.reward > best) {
              best = r.reward;
              action->velocity[0] = ix / static_cast<double>(kSide);
              action->velocity[1] = iy / static_cast<double>(kSide);
              action->power_option = static_cast<int>(power_[i]);
              action->bandwidth_option = static_cast<int>(bandwidth_[j]);
            }
          }
    }
  }

  bool search_;
  std::vector<AllocOption> power_, bandwidth_;
};

// greedy-search:own, a residual base: the one-step flight search of
// greedy-search under the options already in the action (the actor's own
// choice); Decide pairs as greedy and flies the action's options. random's and
// mixed's shares need the step's draws, which are not known before it: the
// search flies them as even and distance.
class OwnOptionsSearch : public Policy {
 public:
  OwnOptionsSearch() : pair_(false) {
    for (AllocOption p : {AllocOption::kEven, AllocOption::kDistance})
      for (AllocOption b : {AllocOption::kEven, AllocOption::kDistance})
        search_.emplace_back(true, std::vector<AllocOption>{p},
                             std::vector<AllocOption>{b});
  }
  void Decide(const BatchEnv& env, int e, int agent, const PairingMask& mask,
              uint8_t* pairing, AgentAction* action) const override {
    // Pairs as greedy, then flies the options the action holds.
    const int power = action->power_option, bw = action->bandwidth_option;
    pair_.Decide(env, e, agent, mask, pairing, action);
    action->power_option = power;
    action->bandwidth_option = bw;
    Complete(env, e, agent, pairing, action);
  }
  bool Complete(const BatchEnv& env, int e, int agent, const uint8_t* pairing,
                AgentAction* action) const override {
    // Random's shares are flown as even's, mixed's as distance's: the
    // search of search_[2 * (power flown as distance) + (bandwidth ...)].
    auto as_distance = [](int o) {
      const auto a = static_cast<AllocOption>(o);
      return a == AllocOption::kDistance || a == AllocOption::kMixed ? 1 : 0;
    };
    const int power = action->power_option, bw = action->bandwidth_option;
    search_[2 * as_distance(power) + as_distance(bw)].Complete(env, e, agent,
                                                               pairing, action);
    action->power_option = power;
    action->bandwidth_option = bw;
    return true;
  }
  bool FliesGivenOptions() const override { return true; }

 private:
  GreedyPolicy pair_;                 // greedy's pairing
  std::vector<GreedyPolicy> search_;  // (even | distance)^2, power first
};

// "even" or "distance" (the options greedy-search chooses from).
bool SearchOption(const std::string& name, AllocOption* out) {
  if (name == "even") {
    *out = AllocOption::kEven;
  } else if (name == "distance") {
    *out = AllocOption::kDistance;
  } else {
    return false;
  }
  return true;
}

}  // namespace

Status MakeBuiltinPolicy(const std::string& name,
                         std::unique_ptr<Policy>* out) {
  if (name == "random") {
    out->reset(new RandomPolicy());
  } else if (name == "nearest") {
    out->reset(new NearestPolicy());
  } else if (name == "greedy") {
    out->reset(new GreedyPolicy(false));
  } else if (name == "greedy-search") {
    out->reset(new GreedyPolicy(true));
  } else if (name.rfind("greedy-search:", 0) == 0) {
    const std::string opts = name.substr(name.find(':') + 1);
    const size_t comma = opts.find(',');
    AllocOption po, bo;
    if (comma == std::string::npos ||
        !SearchOption(opts.substr(0, comma), &po) ||
        !SearchOption(opts.substr(comma + 1), &bo)) {
      return Status::InvalidArgument(
          "policy: '" + name +
          "': greedy-search:POWER,BANDWIDTH takes even or distance for each "
          "(e.g. greedy-search:even,even)");
    }
    out->reset(new GreedyPolicy(true, {po}, {bo}));
  } else {
    return Status::InvalidArgument(
        "policy: unknown '" + name +
        "' (known: random, nearest, greedy, greedy-search, "
        "greedy-search:POWER,BANDWIDTH)");
  }
  return Status::Ok();
}

Status MakeResidualBase(const std::string& name, std::unique_ptr<Policy>* out) {
  const char* known =
      " (known: nearest, greedy, greedy-search, "
      "greedy-search:POWER,BANDWIDTH, greedy-search:own)";
  if (name == "random")
    return Status::InvalidArgument(
        "'random' has no deterministic action to add to" + std::string(known));
  if (name == "greedy-search:own") {
    out->reset(new OwnOptionsSearch());
    return Status::Ok();
  }
  Status s = MakeBuiltinPolicy(name, out);
  if (!s.ok() && name.rfind("greedy-search:", 0) != 0)
    return Status::InvalidArgument("unknown '" + name + "'" + known);
  return s;
}

Status RunRollout(const EnvParams& params, uint64_t seed, const Policy& policy,
                  int episodes, int num_envs, RolloutResult* out) {
  if (episodes < 1) {
    return Status::InvalidArgument("episodes: must be >= 1 (got " +
                                   std::to_string(episodes) + ")");
  }
  num_envs = std::max(1, std::min(num_envs, episodes));
  BatchEnv::Options o;
  o.params = params;
  o.seed = seed;
  o.num_envs = num_envs;
  std::unique_ptr<BatchEnv> env;
  GAMATR_RETURN_IF_ERROR(BatchEnv::Create(o, &env));
  const int M = params.M, N = params.N;
  std::vector<double> ep_sum(M, 0.0), rate_sum(M, 0.0), paired_sum(M, 0.0);
  std::vector<uint8_t> allowed(N), pairing(N);
  std::vector<AgentAction> actions(M);
  int64_t uav_steps = 0;
  int done_episodes = 0;
  for (int round = 0; done_episodes < episodes; ++round) {
    int active = std::min(num_envs, episodes - done_episodes);
    for (int e = 0; e < active; ++e)
      env->Reset(e, static_cast<uint32_t>(round));
    for (int t = 0; t < params.T_max; ++t) {
      for (int e = 0; e < active; ++e) {
        for (int k = 0; k < M; ++k) {
          int agent = env->Order(e)[k];
          PairingMask mask;
          mask.allowed = allowed.data();
          GAMATR_RETURN_IF_ERROR(env->Mask(e, agent, &mask));
          policy.Decide(*env, e, agent, mask, pairing.data(), &actions[k]);
          GAMATR_RETURN_IF_ERROR(env->SubmitPairing(e, agent, pairing.data()));
          for (int n = 0; n < N; ++n) paired_sum[agent] += pairing[n];
        }
        GAMATR_RETURN_IF_ERROR(env->Advance(e, actions.data(), M));
        for (int m = 0; m < M; ++m) {
          ep_sum[m] += env->LastStep(e, m).reward;
          rate_sum[m] += env->LastStep(e, m).mean_mbps;
        }
        uav_steps += M;
      }
    }
    done_episodes += active;
  }
  out->episodes = episodes;
  out->uav_steps = uav_steps;
  out->mean_episode_reward.resize(M);
  out->mean_rate_mbps.resize(M);
  out->mean_paired_gus.resize(M);
  for (int m = 0; m < M; ++m) {
    out->mean_episode_reward[m] = ep_sum[m] / episodes;
    out->mean_rate_mbps[m] =
        rate_sum[m] / (static_cast<double>(episodes) * params.T_max);
    out->mean_paired_gus[m] =
        paired_sum[m] / (static_cast<double>(episodes) * params.T_max);
  }
  return Status::Ok();
}

}  // namespace gamatr::env
