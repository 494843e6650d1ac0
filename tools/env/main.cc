// gamatr-env: the environment model from the command line.
//   eval     one JSON case on stdin -> per-GU rates and per-UAV rewards
//   rollout  whole episodes with a built-in policy -> mean episode reward
//   bench    random actions for a few seconds -> uav_steps_per_s
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "config/config.h"
#include "env/channel.h"
#include "env/env.h"
#include "env/params.h"
#include "env/policies.h"

using gamatr::Status;
using nlohmann::json;
namespace genv = gamatr::env;

namespace {

constexpr int kExitBadInput = 2;

// Exception carrying an input error to the tool's edge.
struct InputError {
  std::string msg;
};

[[noreturn]] void Fail(const std::string& msg) { throw InputError{msg}; }

void Check(const Status& s) {
  if (!s.ok()) Fail(s.message());
}

// Resolves scenario + config file + --set flags into validated params.
struct EnvFlags {
  std::string scenario = "paper-2x8";
  std::string config_path;
  std::vector<std::string> sets;
  uint64_t seed = 1;
  bool seed_given = false;

  void Add(CLI::App* app) {
    app->add_option("--scenario", scenario,
                    "preset: paper-2x8, paper-3x9, paper-4x16");
    app->add_option("--config", config_path, "YAML config file");
    app->add_option("--set", sets, "override, e.g. --set T_max=200");
    app->add_option("--seed", seed, "run seed")
        ->each([this](const std::string&) { seed_given = true; });
  }

  genv::EnvParams Resolve(CLI::App* app) {
    gamatr::config::RunFlags rf;
    rf.config_path = config_path;
    rf.sets = sets;
    if (app->count("--scenario")) rf.scenario = scenario;
    rf.default_scenario = scenario;
    rf.seed_given = seed_given;
    rf.seed = seed;
    gamatr::config::ResolvedRun run;
    Check(gamatr::config::ResolveRun(rf, &run));
    seed = run.seed;
    genv::EnvParams p;
    Check(genv::MakeParams(run.scenario, run.config.sections["env"], &p));
    return p;
  }
};

// ---- eval -----------------------------------------------------------------

double NumberAt(const json& j, const std::string& where) {
  if (!j.is_number()) Fail(where + ": expected a number");
  double v = j.get<double>();
  if (!std::isfinite(v)) Fail(where + ": must be finite");
  return v;
}

const json& ArrayField(const json& c, const char* name) {
  if (!c.contains(name)) Fail(std::string(name) + ": missing");
  const json& a = c.at(name);
  if (!a.is_array()) Fail(std::string(name) + ": expected an array");
  return a;
}

int RunEval() {
  std::string text((std::istreambuf_iterator<char>(std::cin)),
                   std::istreambuf_iterator<char>());
  json c;
  try {
    c = json::parse(text);
  } catch (const json::parse_error& e) {
    Fail(std::string("input: not valid JSON: ") + e.what());
  }
  if (!c.is_object()) Fail("input: expected a JSON object");
  static const std::set<std::string> kKnown = {"uavs",
                                               "gus",
                                               "pairing",
                                               "power_option",
                                               "bandwidth_option",
                                               "random_power",
                                               "random_bandwidth",
                                               "params"};
  for (auto it = c.begin(); it != c.end(); ++it) {
    if (!kKnown.count(it.key())) Fail(it.key() + ": unknown field");
  }

  genv::EnvParams p;
  if (c.contains("params")) {
    const json& jp = c.at("params");
    if (!jp.is_object()) Fail("params: expected an object");
    static const std::set<std::string> kParams = {
        "P_total_dBm", "B_total_Hz", "f_c", "eta_LoS_dB", "n0",     "b_min_Hz",
        "p_min_frac",  "alpha",      "c1",  "c2",         "lambda", "reward"};
    for (auto it = jp.begin(); it != jp.end(); ++it) {
      if (!kParams.count(it.key()))
        Fail("params." + it.key() + ": unknown parameter");
      if (it.key() == "reward") {
        if (!it.value().is_string())
          Fail("params.reward: expected \"paper\" or \"system\"");
        Check(genv::ApplyOverride("reward", it.value().get<std::string>(), &p)
                  .WithContext("params"));
        continue;
      }
      double v = NumberAt(it.value(), "params." + it.key());
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      Check(genv::ApplyOverride(it.key(), buf, &p).WithContext("params"));
    }
  }

  const json& uavs = ArrayField(c, "uavs");
  const json& gus = ArrayField(c, "gus");
  const int M = static_cast<int>(uavs.size());
  const int N = static_cast<int>(gus.size());
  if (M < 1) Fail("uavs: need at least one UAV");
  p.M = M;
  p.N = N;
  // Positions in the case need not lie in the default area.
  Check(p.Validate().WithContext("params"));

  std::vector<double> upos(3 * M), gpos(2 * N);
  for (int m = 0; m < M; ++m) {
    const json& u = uavs[m];
    std::string w = "uavs[" + std::to_string(m) + "]";
    if (!u.is_array() || u.size() != 3) Fail(w + ": expected [x, y, z]");
    for (int i = 0; i < 3; ++i) upos[3 * m + i] = NumberAt(u[i], w);
  }
  for (int n = 0; n < N; ++n) {
    const json& g = gus[n];
    std::string w = "gus[" + std::to_string(n) + "]";
    if (!g.is_array() || g.size() != 2) Fail(w + ": expected [x, y]");
    for (int i = 0; i < 2; ++i) gpos[2 * n + i] = NumberAt(g[i], w);
  }

  auto per_uav = [&](const char* name, bool required) -> const json* {
    if (!c.contains(name)) {
      if (required) Fail(std::string(name) + ": missing");
      return nullptr;
    }
    const json& a = c.at(name);
    if (!a.is_array() || static_cast<int>(a.size()) != M) {
      Fail(std::string(name) + ": expected an array with one entry per UAV (" +
           std::to_string(M) + ")");
    }
    return &a;
  };
  const json& pairing = *per_uav("pairing", true);
  const json& popt = *per_uav("power_option", true);
  const json& bopt = *per_uav("bandwidth_option", true);
  const json* rp = per_uav("random_power", false);
  const json* rb = per_uav("random_bandwidth", false);

  std::vector<int> owner(N, -1);
  std::vector<std::vector<int>> pair(M);
  for (int m = 0; m < M; ++m) {
    std::string w = "pairing[" + std::to_string(m) + "]";
    if (!pairing[m].is_array()) Fail(w + ": expected a list of GU indices");
    if (pairing[m].empty())
      Fail(w + ": UAV " + std::to_string(m) + " serves no GU");
    for (const json& jn : pairing[m]) {
      if (!jn.is_number_integer()) Fail(w + ": GU index must be an integer");
      long long n = jn.get<long long>();
      if (n < 0 || n >= N) {
        Fail(w + ": GU index " + std::to_string(n) + " out of range [0, " +
             std::to_string(N) + ")");
      }
      if (owner[n] != -1) {
        Fail(w + ": GU " + std::to_string(n) +
             " is paired twice (also with UAV " + std::to_string(owner[n]) +
             ")");
      }
      owner[n] = m;
      pair[m].push_back(static_cast<int>(n));
    }
  }

  genv::ChannelConsts k(p);
  json rates = json::array(), rewards = json::array();
  std::vector<double> means(M), stds(M);
  std::vector<int> counts(M);
  for (int m = 0; m < M; ++m) {
    const int s = static_cast<int>(pair[m].size());
    auto option = [&](const json& a, const char* name) {
      std::string w = std::string(name) + "[" + std::to_string(m) + "]";
      if (!a[m].is_number_integer()) Fail(w + ": expected an integer 1-4");
      int v = a[m].get<int>();
      if (v < 1 || v > 4)
        Fail(w + ": must be 1-4 (got " + std::to_string(v) + ")");
      return static_cast<genv::AllocOption>(v);
    };
    genv::AllocOption po = option(popt, "power_option");
    genv::AllocOption bo = option(bopt, "bandwidth_option");
    auto draws = [&](const json* a, const char* name, genv::AllocOption o) {
      std::vector<double> u(s, 0.5);
      bool needed =
          o == genv::AllocOption::kRandom || o == genv::AllocOption::kMixed;
      if (!needed) return u;
      std::string w = std::string(name) + "[" + std::to_string(m) + "]";
      if (!a)
        Fail(std::string(name) + ": missing (needed by option " +
             std::to_string(static_cast<int>(o)) + " of UAV " +
             std::to_string(m) + ")");
      const json& v = (*a)[m];
      if (!v.is_array() || static_cast<int>(v.size()) != s) {
        Fail(w + ": expected " + std::to_string(s) +
             " draws, one per paired GU");
      }
      for (int i = 0; i < s; ++i) {
        u[i] = NumberAt(v[i], w);
        if (!(u[i] > 0 && u[i] <= 1)) Fail(w + ": draws must be in (0, 1]");
      }
      return u;
    };
    std::vector<double> up = draws(rp, "random_power", po);
    std::vector<double> ub = draws(rb, "random_bandwidth", bo);
    std::vector<double> gxy(2 * s), work(3 * s), r(s);
    for (int i = 0; i < s; ++i) {
      gxy[2 * i] = gpos[2 * pair[m][i]];
      gxy[2 * i + 1] = gpos[2 * pair[m][i] + 1];
    }
    genv::UavRatesResult res =
        genv::UavRates(p, k, &upos[3 * m], gxy.data(), s, po, bo, up.data(),
                       ub.data(), work.data(), r.data());
    rates.push_back(r);
    rewards.push_back(res.reward);
    means[m] = res.mean_mbps;
    stds[m] = res.std_mbps;
    counts[m] = s;
  }
  if (p.system_reward()) {
    // Every UAV gets the mean minus lambda times the std over all N GUs.
    const double r = genv::SystemReward(means.data(), stds.data(),
                                        counts.data(), M, p.lambda);
    for (auto& v : rewards) v = r;
  }
  json out = {{"rates_mbps", rates}, {"reward", rewards}};
  std::cout << out.dump() << "\n";
  return 0;
}

// ---- rollout ----------------------------------------------------------------

int RunRolloutCmd(const genv::EnvParams& p, uint64_t seed,
                  const std::string& policy_name, int episodes, int envs) {
  std::unique_ptr<genv::Policy> policy;
  Check(genv::MakeBuiltinPolicy(policy_name, &policy));
  genv::RolloutResult r;
  auto t0 = std::chrono::steady_clock::now();
  Check(genv::RunRollout(p, seed, *policy, episodes, envs, &r));
  double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  std::printf("policy: %s  M=%d N=%d  episodes=%lld  seed=%llu  T_max=%d\n",
              policy_name.c_str(), p.M, p.N, static_cast<long long>(r.episodes),
              static_cast<unsigned long long>(seed), p.T_max);
  for (int m = 0; m < p.M; ++m) {
    std::printf(
        "uav %d: mean_episode_reward %.3f  mean_rate_mbps %.4f  "
        "mean_paired_gus %.3f\n",
        m + 1, r.mean_episode_reward[m], r.mean_rate_mbps[m],
        r.mean_paired_gus[m]);
  }
  std::printf("uav_steps_per_s: %.0f\n", r.uav_steps / secs);
  std::printf("mean_episode_reward:");
  for (int m = 0; m < p.M; ++m) std::printf(" %.3f", r.mean_episode_reward[m]);
  std::printf("\n");
  return 0;
}

// ---- bench ------------------------------------------------------------------

int RunBench(const genv::EnvParams& p, uint64_t seed, int envs, double seconds,
             bool observe) {
  genv::BatchEnv::Options o;
  o.params = p;
  o.seed = seed;
  o.num_envs = envs;
  std::unique_ptr<genv::BatchEnv> env;
  Check(genv::BatchEnv::Create(o, &env));
  const int M = p.M, N = p.N;
  // A pool of random joint actions: each a partition of the GUs with every
  // UAV serving at least one, which is feasible in any pairing order.
  constexpr int kPool = 4096;
  std::mt19937_64 rng(seed);
  std::vector<uint8_t> pool_pair(static_cast<size_t>(kPool) * M * N, 0);
  std::vector<genv::AgentAction> pool_act(static_cast<size_t>(kPool) * M);
  std::uniform_real_distribution<double> uv(-1.0, 1.0);
  for (int i = 0; i < kPool; ++i) {
    std::vector<int> gus(N);
    for (int n = 0; n < N; ++n) gus[n] = n;
    std::shuffle(gus.begin(), gus.end(), rng);
    for (int n = 0; n < N; ++n) {
      int m = n < M ? n : static_cast<int>(rng() % M);
      pool_pair[(static_cast<size_t>(i) * M + m) * N + gus[n]] = 1;
    }
    for (int m = 0; m < M; ++m) {
      genv::AgentAction& a = pool_act[static_cast<size_t>(i) * M + m];
      a.agent = m;
      for (double& v : a.velocity) v = uv(rng);
      a.power_option = 1 + static_cast<int>(rng() % 4);
      a.bandwidth_option = 1 + static_cast<int>(rng() % 4);
    }
  }
  std::vector<float> obs(env->layout().dim);
  std::vector<uint8_t> allowed(N);
  std::vector<uint32_t> episode(envs, 0);
  int64_t uav_steps = 0;
  size_t next = 0;
  float sink = 0;
  auto t0 = std::chrono::steady_clock::now();
  double elapsed = 0;
  while (elapsed < seconds) {
    for (int rep = 0; rep < 64; ++rep) {
      for (int e = 0; e < envs; ++e) {
        const size_t slot = next++ % kPool;
        for (int k = 0; k < M; ++k) {
          int agent = env->Order(e)[k];
          genv::PairingMask mask;
          mask.allowed = allowed.data();
          Check(env->Mask(e, agent, &mask));
          if (observe) {
            env->Observe(e, agent, obs.data());
            sink += obs[0];
          }
          Check(
              env->SubmitPairing(e, agent, &pool_pair[(slot * M + agent) * N]));
        }
        Check(env->Advance(e, &pool_act[slot * M], M));
        uav_steps += M;
        if (env->Done(e)) env->Reset(e, ++episode[e]);
      }
    }
    elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count();
  }
  std::printf("scenario M=%d N=%d envs=%d observe=%d seconds=%.2f (sink %g)\n",
              M, N, envs, observe ? 1 : 0, elapsed, static_cast<double>(sink));
  std::printf("env_steps_per_s: %.0f\n",
              uav_steps / static_cast<double>(M) / elapsed);
  std::printf("uav_steps_per_s: %.0f\n", uav_steps / elapsed);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gamatr-env: the UAV-BS environment model"};
  app.require_subcommand(1);

  CLI::App* eval =
      app.add_subcommand("eval", "rates and rewards of one JSON case on stdin");

  EnvFlags roll_flags;
  std::string policy = "random";
  int episodes = 10, roll_envs = 1;
  CLI::App* rollout =
      app.add_subcommand("rollout", "mean episode reward of a built-in policy");
  roll_flags.Add(rollout);
  rollout->add_option("--policy", policy,
                      "random | nearest | greedy | greedy-search");
  rollout->add_option("--episodes", episodes, "episodes to run");
  rollout->add_option("--envs", roll_envs, "environments stepped together");

  EnvFlags bench_flags;
  bench_flags.scenario = "paper-4x16";
  int bench_envs = 16;
  double seconds = 3.0;
  bool no_observe = false;
  CLI::App* bench =
      app.add_subcommand("bench", "steps per second under random actions");
  bench_flags.Add(bench);
  bench->add_option("--envs", bench_envs, "environments stepped together (K)");
  bench->add_option("--seconds", seconds, "duration");
  bench->add_flag("--no-observe", no_observe, "skip building observations");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*eval) return RunEval();
    if (*rollout) {
      genv::EnvParams p = roll_flags.Resolve(rollout);
      if (roll_envs < 1 || roll_envs > 65536)
        Fail("--envs: must be in [1, 65536]");
      return RunRolloutCmd(p, roll_flags.seed, policy, episodes, roll_envs);
    }
    if (*bench) {
      genv::EnvParams p = bench_flags.Resolve(bench);
      if (bench_envs < 1 || bench_envs > 65536)
        Fail("--envs: must be in [1, 65536]");
      return RunBench(p, bench_flags.seed, bench_envs, seconds, !no_observe);
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "gamatr-env: error: %s\n", e.msg.c_str());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-env: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
