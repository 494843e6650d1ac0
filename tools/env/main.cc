// gamatr-env: the environment model from the command line.
//   eval     one JSON case on stdin -> per-GU rates and per-UAV rewards
//   rollout  whole episodes with a built-in policy -> mean episode reward
//   bench    random actions for a few seconds -> uav_steps_per_s
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "common/cli.h"
#include "config/config.h"
#include "env/channel.h"
#include "env/digest.h"
#include "env/env.h"
#include "env/eval_case.h"
#include "env/params.h"
#include "env/policies.h"

using gamatr::Status;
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

int RunEval() {
  std::string text((std::istreambuf_iterator<char>(std::cin)),
                   std::istreambuf_iterator<char>());
  std::string out;
  Check(genv::EvalCase(text, &out));
  std::cout << out << "\n";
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
  // Exact (C99 hex floats), for bit-for-bit comparisons; the rounded line
  // stays last.
  std::printf("mean_episode_reward_hex:");
  for (int m = 0; m < p.M; ++m) std::printf(" %a", r.mean_episode_reward[m]);
  std::printf("\n");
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
  const std::clock_t c0 = std::clock();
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
  // Per CPU second too: on a shared machine the wall-clock rate counts the
  // time the process waited for a core.
  const double cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf("env_steps_per_s: %.0f\n",
              uav_steps / static_cast<double>(M) / elapsed);
  std::printf("uav_steps_per_cpu_s: %.0f\n",
              cpu_s > 0 ? uav_steps / cpu_s : 0.0);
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

  EnvFlags digest_flags;
  genv::DigestOptions digest;
  CLI::App* digest_cmd = app.add_subcommand(
      "digest", "hash of every value of a random-policy rollout");
  digest_flags.Add(digest_cmd);
  digest_cmd->add_option("--envs", digest.num_envs, "environments (K)");
  digest_cmd->add_option("--steps", digest.steps, "steps per env");

  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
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
    if (*digest_cmd) {
      digest.params = digest_flags.Resolve(digest_cmd);
      digest.seed = digest_flags.seed;
      if (digest.num_envs < 1 || digest.num_envs > 65536)
        Fail("--envs: must be in [1, 65536]");
      genv::RolloutDigests h;
      Check(genv::RolloutDigest(digest, &h));
      std::printf("digest: %016llx\n", static_cast<unsigned long long>(h.all));
      std::printf("digest_state: %016llx\n",
                  static_cast<unsigned long long>(h.state));
      std::printf("digest_observations: %016llx\n",
                  static_cast<unsigned long long>(h.observations));
      return 0;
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
