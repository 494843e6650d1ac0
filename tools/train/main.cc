// gamatr-train: trains one algorithm in one process (in-process rollouts).
// Prints a progress line per iteration and writes the learning curve as CSV.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "bus/metrics.h"
#include "common/blas.h"
#include "common/cli.h"
#include "common/csv_rows.h"
#include "common/paths.h"
#include "common/process.h"
#include "config/config.h"
#include "env/params.h"
#include "env/policies.h"
#include "rl/imitation.h"
#include "rl/learner.h"
#include "rl/policy_weights.h"
#include "rl/rollout.h"
#include "rl/source.h"

using gamatr::Status;
namespace genv = gamatr::env;
namespace rl = gamatr::rl;

namespace {

using gamatr::tool::Check;
using gamatr::tool::Failure;

// Mean episode reward per agent over `episodes` whole episodes (one per
// env) of the evaluation seed, every agent playing its actor (sampled, or
// its modes if `deterministic`) or its entry of `builtin`.
std::vector<double> Evaluate(const genv::EnvParams& params, uint64_t seed,
                             int episodes, std::vector<rl::Actor> actors,
                             std::vector<const genv::Policy*> builtin,
                             std::vector<rl::TraceStep>* trace = nullptr,
                             bool deterministic = false,
                             rl::RolloutBatch* batch = nullptr) {
  rl::InProcessSource::Options o;
  o.deterministic = deterministic;
  o.params = params;
  o.seed = seed;
  o.num_envs = episodes;
  o.builtin = std::move(builtin);
  o.trace = trace;
  std::unique_ptr<rl::InProcessSource> src;
  Check(rl::InProcessSource::Create(o, std::move(actors), &src), 1);
  rl::RolloutBatch b;
  Check(src->Collect(0, 0, &b), 1);
  std::vector<double> r = b.MeanEpisodeReward();
  if (batch) *batch = std::move(b);
  return r;
}

// Per agent, the share of steps at each power and bandwidth option (1..4:
// random, even, distance, mixed) in `b`:
// "eval_<mode>_options uav M power a b c d bandwidth a b c d" (percent).
void PrintOptionShares(const rl::RolloutBatch& b, const char* mode) {
  const size_t steps = static_cast<size_t>(b.T) * b.E;
  for (int m = 0; m < b.M; ++m) {
    double power[4] = {}, band[4] = {};
    for (size_t i = 0; i < steps; ++i) {
      power[b.power[i * b.M + m]] += 100.0 / steps;
      band[b.bandwidth[i * b.M + m]] += 100.0 / steps;
    }
    std::printf(
        "eval_%s_options: uav %d power %.1f %.1f %.1f %.1f bandwidth "
        "%.1f %.1f %.1f %.1f\n",
        mode, m + 1, power[0], power[1], power[2], power[3], band[0], band[1],
        band[2], band[3]);
  }
}

// The last `steps` steps of one evaluation episode of the final policies:
// "step,kind,id,x,y,z,uav" rows, kind uav or gu, ids and uav 1-based (uav:
// the UAV serving the GU at that step; a UAV's own row repeats its id).
void WriteTrace(const std::string& path, const genv::EnvParams& params,
                uint64_t seed, std::vector<rl::Actor> actors,
                std::vector<const genv::Policy*> builtin, int steps) {
  std::vector<rl::TraceStep> trace;
  Evaluate(params, seed, 1, std::move(actors), std::move(builtin), &trace);
  std::ofstream out(path);
  out << "step,kind,id,x,y,z,uav\n";
  const size_t from =
      trace.size() > static_cast<size_t>(steps) ? trace.size() - steps : 0;
  for (size_t i = from; i < trace.size(); ++i) {
    const rl::TraceStep& t = trace[i];
    for (int m = 0; m < params.M; ++m) {
      out << t.step + 1 << ",uav," << m + 1 << "," << t.uav_pos[3 * m] << ","
          << t.uav_pos[3 * m + 1] << "," << t.uav_pos[3 * m + 2] << "," << m + 1
          << "\n";
    }
    for (int n = 0; n < params.N; ++n) {
      out << t.step + 1 << ",gu," << n + 1 << "," << t.gu_pos[2 * n] << ","
          << t.gu_pos[2 * n + 1] << ",0," << t.gu_uav[n] + 1 << "\n";
    }
  }
  out.flush();
  if (!out) throw Failure{1, path + ": cannot write"};
  std::printf(
      "trace: %s (steps %zu-%zu of one evaluation episode, seed %llu)\n",
      path.c_str(), from + 1, trace.size(),
      static_cast<unsigned long long>(seed));
}

// What a best-response report compares: agent `br` (0-based) under the
// responder's profile against the profile it responds to, on
// `eval_episodes` evaluation episodes of `eval_seed`.
struct BestResponseReport {
  const genv::EnvParams* params = nullptr;
  uint64_t eval_seed = 0;
  int eval_episodes = 0;
  int br = 0;
  std::string against;  // as given: a checkpoint or a built-in policy
  bool against_checkpoint = false;
  std::string kind;  // "trained (own)", "trained (fresh)", "deviation P"
};

// Prints the best_response lines: agent br's reward under `actors` /
// `builtin` (the response) and under `base_actors` / `base_builtin` (the
// profile responded to), the gain and its fraction of the latter.
void PrintBestResponse(const BestResponseReport& r,
                       std::vector<rl::Actor> actors,
                       std::vector<const genv::Policy*> builtin,
                       std::vector<rl::Actor> base_actors,
                       std::vector<const genv::Policy*> base_builtin) {
  const genv::EnvParams& params = *r.params;
  const std::vector<double> with_br =
      Evaluate(params, r.eval_seed, r.eval_episodes, std::move(actors),
               std::move(builtin));
  const std::vector<double> base =
      Evaluate(params, r.eval_seed, r.eval_episodes, std::move(base_actors),
               std::move(base_builtin));
  const int br = r.br;
  const double gain = with_br[br] - base[br];
  std::printf(
      "best_response: uav %d against %s: %.1f under the best response, "
      "%.1f under %s (%d episodes, seed %llu)\n",
      br + 1, r.against.c_str(), with_br[br], base[br],
      r.against_checkpoint ? "the checkpoint" : r.against.c_str(),
      r.eval_episodes, static_cast<unsigned long long>(r.eval_seed));
  std::printf("best_response_kind: %s\n", r.kind.c_str());
  // Every agent's reward under both profiles.
  std::printf("best_response_rewards: response");
  for (double v : with_br) std::printf(" %.1f", v);
  std::printf(" | profile");
  for (double v : base) std::printf(" %.1f", v);
  std::printf("\n");
  std::printf("best_response_gain: %.3f\n", gain);
  std::printf("best_response_gain_fraction: %.4f\n",
              base[br] != 0 ? gain / std::abs(base[br]) : 0.0);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Times `repeats` updates on one collected batch (the first iteration's),
// phase by phase, and prints each and their medians.
void BenchUpdate(rl::Learner* learner, rl::InProcessSource* source,
                 int repeats) {
  rl::RolloutBatch batch;
  Check(source->Collect(learner->iteration(), learner->version(), &batch), 1);
  std::printf(
      "bench-update: algo=%s samples/agent=%d (T=%d x E=%d) "
      "threads=%d blas=%s\n",
      learner->options().algo.c_str(), batch.T * batch.E, batch.T, batch.E,
      torch::get_num_threads(), gamatr::LoadedBlasCore().c_str());
  std::vector<double> total, values, actors, critic;
  const int64_t before = gamatr::PeakResidentBytes();
  const bool reset = gamatr::ResetPeakResident();
  for (int r = 0; r < repeats; ++r) {
    rl::UpdateStats st;
    auto t0 = std::chrono::steady_clock::now();
    Check(learner->Update(batch, &st), 1);
    total.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
            .count());
    values.push_back(st.values_s);
    actors.push_back(st.actors_s);
    critic.push_back(st.critic_s);
    std::printf(
        "update %d  total %.3f s  values %.3f  actors %.3f  critic "
        "%.3f ",
        r + 1, total.back(), values.back(), actors.back(), critic.back());
    // Per agent: line-search trials and the accepted step's KL.
    for (const auto& a : st.agents)
      std::printf(" | agent %d trials %d kl %.4f", a.agent + 1, a.backtracks,
                  a.kl);
    std::printf("\n");
  }
  std::printf("median  total %.3f s  values %.3f  actors %.3f  critic %.3f\n",
              Median(total), Median(values), Median(actors), Median(critic));
  // The process's peak resident set while updating (the collected batch,
  // the models and LibTorch included); without the reset, since start.
  std::printf("peak RSS: %.1f MiB during the updates (%.1f MiB before)%s\n",
              gamatr::PeakResidentBytes() / 1048576.0, before / 1048576.0,
              reset ? "" : " [peak not reset: since start]");
}

// Keeps the header and the rows of iterations <= `keep` of a learning-curve
// CSV; returns the env_steps of the last kept row.
int64_t TrimCsv(const std::string& path, int64_t keep) {
  std::string last;
  Check(gamatr::TrimCsvRows(path, keep, &last), 1);
  const auto c1 = last.find(',');
  return c1 == std::string::npos ? 0 : std::atoll(last.c_str() + c1 + 1);
}

// Every flag's value, as parsed.
struct TrainFlags {
  std::string scenario = "paper-2x8", algo, config_path, csv_path, ckpt_path,
              resume_path;
  std::vector<std::string> sets;
  int iterations = 10, envs = 0, ckpt_every = 0;
  int64_t until = 0;
  uint64_t seed = 1;
  std::string against, deviation, br_init = "own";
  int br_uav = 0, eval_episodes = 8;
  uint64_t eval_seed = rl::kEvalSeed;
  std::string trace_path, episodes_path;
  int trace_steps = 25;
  bool evaluate = false;
  bool write_policy = false;
  int bench_update = 0;
  std::string dump_path, dump_dir;
};

void AddFlags(CLI::App& app, TrainFlags* f) {
  app.add_option("--scenario", f->scenario,
                 "preset: paper-2x8, paper-3x9, paper-4x16");
  app.add_option("--algo", f->algo,
                 "ippo, matr, hatrpo, graph-matr, attention-matr, ga-matr");
  app.add_option("--iterations", f->iterations, "training iterations");
  app.add_option("--until", f->until,
                 "train until this many iterations in all (with --resume: "
                 "those of the checkpoint count)");
  app.add_option("--seed", f->seed, "run seed");
  app.add_option("--envs", f->envs, "environments per iteration (train.envs)");
  app.add_option("--config", f->config_path,
                 "YAML config file (sections env, train)");
  app.add_option("--set", f->sets,
                 "override: KEY=VALUE (env) or train.KEY=VALUE");
  app.add_option(
      "--csv", f->csv_path,
      "learning-curve CSV (default runs/<algo>-<scenario>-s<seed>.csv)");
  app.add_option("--checkpoint", f->ckpt_path,
                 "checkpoint file written at the end");
  app.add_option("--checkpoint-every", f->ckpt_every,
                 "also write the checkpoint every N iterations");
  app.add_option("--resume", f->resume_path, "continue from this checkpoint");
  app.add_option("--best-response", f->br_uav,
                 "train only this UAV (1..M) against --against, frozen");
  app.add_option("--against", f->against,
                 "the frozen others: a checkpoint or a built-in policy "
                 "(random, nearest, greedy, greedy-search)");
  app.add_option("--deviation", f->deviation,
                 "best response: play the UAV by this built-in policy "
                 "(random, nearest, greedy, greedy-search, or "
                 "greedy-search:POWER,BANDWIDTH with each even or distance: "
                 "the search with those options) instead of training it, "
                 "and report its gain");
  app.add_option("--br-init", f->br_init,
                 "best response: own (default; the --against checkpoint's "
                 "actor, or --resume's actor and critic) or fresh (a new "
                 "actor and critic)");
  app.add_option("--eval-episodes", f->eval_episodes,
                 "best response: evaluation episodes (default 8)");
  app.add_option("--eval-seed", f->eval_seed,
                 "best response and --trace: seed of the evaluation episodes");
  app.add_option("--trace", f->trace_path,
                 "after training, write the positions and pairing of the "
                 "last --trace-steps steps of one evaluation episode (CSV)");
  app.add_option("--episodes-csv", f->episodes_path,
                 "write every training episode's reward per UAV: one row "
                 "per env when its episode ends (iteration, episode, env, "
                 "reward_uav1..M)");
  app.add_option("--trace-steps", f->trace_steps,
                 "steps in the --trace file (default 25; at most T_max)");
  app.add_flag("--evaluate", f->evaluate,
               "evaluate the --resume checkpoint on --eval-episodes episodes "
               "of --eval-seed, sampled and deterministic, and exit");
  app.add_flag("--write-policy", f->write_policy,
               "write the --resume checkpoint's policy file (CKPT.policy: "
               "its actors without LibTorch, for gamatr.load_policy; every "
               "checkpoint this build writes has one) and exit");
  app.add_option("--bench-update", f->bench_update,
                 "benchmark: time this many updates on one collected batch "
                 "and exit");
  app.add_option("--dump-first-batch", f->dump_path,
                 "write the first batch's obs and rewards");
  app.add_option("--dump-batches", f->dump_dir,
                 "write every batch's obs and rewards to DIR/batch-<iter>.bin");
}

// What the run is: the config file and flags resolved.
struct Run {
  std::string scenario;
  uint64_t seed = 1;
  genv::EnvParams params;
  rl::TrainOptions opts;
};

Run ResolveRun(const CLI::App& app, const TrainFlags& f) {
  gamatr::config::RunFlags rf;
  rf.config_path = f.config_path;
  rf.sets = f.sets;
  if (app.count("--scenario")) rf.scenario = f.scenario;
  rf.seed_given = app.count("--seed") > 0;
  rf.seed = f.seed;
  gamatr::config::ResolvedRun resolved;
  Check(gamatr::config::ResolveRun(rf, &resolved));
  gamatr::config::Config& cfg = resolved.config;
  Run run;
  run.scenario = resolved.scenario;
  run.seed = resolved.seed;
  Check(genv::MakeParams(run.scenario, cfg.sections["env"], &run.params));
  Check(rl::ApplyTrainOverrides(cfg.sections["train"], &run.opts));
  if (!f.algo.empty()) run.opts.algo = f.algo;
  if (app.count("--envs")) {
    if (f.envs < 1) throw Failure{2, "--envs: must be >= 1"};
    run.opts.envs = f.envs;
  }
  Check(run.opts.Validate());
  return run;
}

// The flags' checks against each other and the run (usage errors, exit 2),
// and the files the run reads or writes, before any work.
void CheckFlags(const CLI::App& app, const TrainFlags& f, const Run& run) {
  if (f.iterations < 1) throw Failure{2, "--iterations: must be >= 1"};
  if (app.count("--until") && f.until < 1)
    throw Failure{2, "--until: must be >= 1"};
  if (app.count("--checkpoint-every") && f.ckpt_every < 1)
    throw Failure{2, "--checkpoint-every: must be >= 1"};
  const bool best_response = app.count("--best-response") > 0;
  const int M = run.params.M;
  if (best_response && (f.br_uav < 1 || f.br_uav > M)) {
    throw Failure{2, "--best-response: must be a UAV in 1.." +
                         std::to_string(M) + " (got " +
                         std::to_string(f.br_uav) + ")"};
  }
  if (best_response != !f.against.empty()) {
    throw Failure{2, best_response ? "--against: needed by --best-response"
                                   : "--against: needs --best-response"};
  }
  if (f.eval_episodes < 1) throw Failure{2, "--eval-episodes: must be >= 1"};
  if (!f.deviation.empty()) {
    if (!best_response) throw Failure{2, "--deviation: needs --best-response"};
    std::unique_ptr<genv::Policy> p;
    if (!genv::MakeBuiltinPolicy(f.deviation, &p).ok()) {
      throw Failure{2,
                    "--deviation: must be a built-in policy (random, "
                    "nearest, greedy, greedy-search, "
                    "greedy-search:POWER,BANDWIDTH), got '" +
                        f.deviation + "'"};
    }
    if (!f.resume_path.empty())
      throw Failure{2, "--deviation: trains nothing; --resume has no use"};
  }
  if (f.br_init != "own" && f.br_init != "fresh")
    throw Failure{2,
                  "--br-init: must be own or fresh (got '" + f.br_init + "')"};
  if (app.count("--br-init") && !best_response)
    throw Failure{2, "--br-init: needs --best-response"};
  if (f.br_init == "fresh" && !f.resume_path.empty()) {
    throw Failure{2,
                  "--br-init: fresh starts a new actor and critic; "
                  "--resume has no use"};
  }
  if (f.trace_steps < 1) throw Failure{2, "--trace-steps: must be >= 1"};
  const std::pair<const char*, const std::string*> outputs[] = {
      {"--csv", &f.csv_path},
      {"--checkpoint", &f.ckpt_path},
      {"--trace", &f.trace_path},
      {"--episodes-csv", &f.episodes_path},
      {"--dump-first-batch", &f.dump_path}};
  for (const auto& [flag, path] : outputs)
    if (!path->empty()) Check(gamatr::CheckWritableFile(flag, *path));
  if (!f.resume_path.empty())
    Check(gamatr::CheckReadableFile("--resume", f.resume_path));
}

// Who plays what in a best response: the others play the --against
// checkpoint's actors (`ref`) or a built-in policy (`opponent`), frozen;
// agent `br` learns (from the checkpoint's actor unless --resume or
// --br-init fresh) or plays the built-in `deviation`.
struct BestResponse {
  int br = 0;
  std::unique_ptr<genv::Policy> opponent, deviation;
  std::unique_ptr<rl::Learner> ref;
  std::vector<const genv::Policy*> builtin;       // the response's profile
  std::vector<const genv::Policy*> base_builtin;  // the profile responded to
  BestResponseReport report;
};

// Sets up the best response of --best-response against --against and
// freezes the learner's other agents.
void SetUpBestResponse(const TrainFlags& f, const Run& run,
                       rl::Learner* learner, BestResponse* b) {
  const int M = run.params.M;
  b->br = f.br_uav - 1;
  if (genv::MakeBuiltinPolicy(f.against, &b->opponent).ok()) {
    b->builtin.assign(M, b->opponent.get());
    b->builtin[b->br] = nullptr;
    b->base_builtin.assign(M, b->opponent.get());
  } else {
    std::string ref_algo;
    Status s = rl::Learner::CheckpointAlgo(f.against, &ref_algo);
    if (!s.ok()) {
      throw Failure{2, "--against: '" + f.against +
                           "' is neither a built-in policy (random, "
                           "nearest, greedy, greedy-search) nor a "
                           "checkpoint: " +
                           s.message()};
    }
    rl::TrainOptions ro = run.opts;
    ro.algo = ref_algo;
    Check(rl::Learner::Create(ro, run.params, run.seed, &b->ref));
    Check(b->ref->Load(f.against).WithContext("--against"));
    for (int m = 0; m < M; ++m) {
      if (m == b->br && (!f.resume_path.empty() || f.br_init == "fresh"))
        continue;
      Check(learner->SetActorParameters(m, b->ref->ActorParameters(m)), 1);
    }
  }
  std::vector<bool> frozen(M, true);
  frozen[b->br] = false;
  Check(learner->SetFrozen(frozen));
  if (!f.deviation.empty())
    Check(genv::MakeBuiltinPolicy(f.deviation, &b->deviation));
  BestResponseReport& r = b->report;
  r.params = &run.params;
  r.eval_seed = f.eval_seed;
  r.eval_episodes = f.eval_episodes;
  r.br = b->br;
  r.against = f.against;
  r.against_checkpoint = b->ref != nullptr;
  r.kind =
      b->deviation ? "deviation " + f.deviation : "trained (" + f.br_init + ")";
}

// Agent br's deviation: the others as frozen, agent br by the built-in
// deviation; nothing is trained.
void ReportDeviation(const BestResponse& b, rl::Learner* learner, int M) {
  std::vector<const genv::Policy*> dev = b.builtin;
  if (dev.empty()) dev.assign(M, nullptr);
  dev[b.br] = b.deviation.get();
  PrintBestResponse(b.report, learner->actors(), dev,
                    b.ref ? b.ref->actors() : learner->actors(),
                    b.base_builtin);
}

// --evaluate: the checkpoint's rewards and option shares, sampled and
// deterministic.
void EvaluateCheckpoint(const TrainFlags& f, const Run& run,
                        rl::Learner* learner,
                        const std::vector<const genv::Policy*>& builtin) {
  if (f.resume_path.empty()) throw Failure{2, "--evaluate: needs --resume"};
  for (const bool det : {false, true}) {
    rl::RolloutBatch b;
    const std::vector<double> r =
        Evaluate(run.params, f.eval_seed, f.eval_episodes, learner->actors(),
                 builtin, nullptr, det, &b);
    const char* mode = det ? "deterministic" : "sampled";
    std::printf("eval_%s:", mode);
    for (double v : r) std::printf(" %.10f", v);
    std::printf("\n");
    PrintOptionShares(b, mode);
  }
}

// train.imitate on a fresh run: the actors (those not frozen) fitted to
// the built-in policy's play before the first iteration, with a progress
// line every 50 windows and after the last.
void ImitateBuiltin(const Run& run, rl::Learner* learner) {
  const rl::TrainOptions& o = run.opts;
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](int i, const rl::ImitationStats& st) {
    if ((i + 1) % 50 != 0 && i + 1 != o.imitate_iterations) return;
    std::printf("imitate %s %d/%d", o.imitate.c_str(), i + 1,
                o.imitate_iterations);
    for (const auto& a : st.agents) {
      std::printf(
          " | uav %d vel_mse %.4f pairing_nll %.3f power %.2f bandwidth "
          "%.2f",
          a.agent + 1, a.vel_mse, a.pairing_nll, a.power_match,
          a.bandwidth_match);
    }
    std::printf(" | critic_loss %.4f\n", st.critic_loss);
    std::fflush(stdout);
  };
  Check(rl::Imitate(run.params, run.seed, learner, progress), 1);
  std::printf("imitate: %.1f s\n", std::chrono::duration<double>(
                                       std::chrono::steady_clock::now() - t0)
                                       .count());
}

// The learning curve: one CSV row per iteration. Resuming appends to the
// run's CSV after dropping rows past the checkpoint (a run killed between
// its CSV row and its checkpoint), so no iteration is recorded twice.
// The last column, iteration_episodes, is the batch's episodes' worth of
// env-steps (T x envs / T_max); a CSV written before it had the column is
// continued without it.
class CurveCsv {
 public:
  CurveCsv(const std::string& path, bool resume, int64_t iteration, int M)
      : path_(path) {
    const bool append = resume && std::filesystem::exists(path);
    if (append) {
      env_steps_ = TrimCsv(path, iteration);
      std::ifstream in(path);
      std::string header;
      std::getline(in, header);
      episodes_column_ =
          header.size() >= kEpisodesColumn.size() &&
          header.compare(header.size() - kEpisodesColumn.size(),
                         kEpisodesColumn.size(), kEpisodesColumn) == 0;
    }
    out_.open(path, append ? std::ios::app : std::ios::trunc);
    if (!out_) throw Failure{1, path + ": cannot open for writing"};
    if (append) return;
    out_ << "iteration,env_steps,uav_steps,samples_per_s,collect_s,update_s,"
            "critic_loss";
    for (const char* col : {"reward_uav", "rate_mbps_uav", "kl_uav", "gus_uav"})
      for (int m = 0; m < M; ++m) out_ << "," << col << m + 1;
    out_ << kEpisodesColumn << "\n";
  }
  // env_steps so far, the rows before this run's included.
  int64_t Add(int64_t env_steps) { return env_steps_ += env_steps; }
  void Row(int64_t iteration, int M, double sps, double collect_s,
           double update_s, double critic_loss,
           const std::vector<std::vector<double>>& per_agent,
           double iteration_episodes) {
    out_ << iteration << "," << env_steps_ << "," << env_steps_ * M << ","
         << sps << "," << collect_s << "," << update_s << "," << critic_loss;
    for (const auto& col : per_agent)
      for (double v : col) out_ << "," << v;
    if (episodes_column_) out_ << "," << iteration_episodes;
    out_ << "\n";
    out_.flush();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  inline static const std::string kEpisodesColumn =
      std::string(",") + gamatr::bus::metrics::kIterationEpisodes;
  std::ofstream out_;
  int64_t env_steps_ = 0;
  bool episodes_column_ = true;
};

// Every training episode's reward per UAV: the envs' rewards summed over
// the windows of an episode, one row per env when it ends. An episode whose
// first window this process did not collect (a resume mid-episode) is not
// written. Resuming drops rows past the checkpoint, as CurveCsv does.
class EpisodeCsv {
 public:
  EpisodeCsv(const std::string& path, bool resume, int64_t iteration, int M)
      : M_(M) {
    const bool append = resume && std::filesystem::exists(path);
    if (append) TrimCsv(path, iteration);
    out_.open(path, append ? std::ios::app : std::ios::trunc);
    if (!out_) throw Failure{1, path + ": cannot open for writing"};
    if (append) return;
    out_ << "iteration,episode,env";
    for (int m = 0; m < M; ++m) out_ << ",reward_uav" << m + 1;
    out_ << "\n";
  }
  // The batch of `iteration` (1-based, as in the curve), env e over the
  // window rollout.Window(iteration - 1, e). An env's episode is written
  // when its window ends it, if its first step was collected here (not the
  // shortened first episode of a staggered env or a resumed run).
  void Add(const rl::RolloutBatch& b, const rl::NetRollout& rollout,
           int64_t iteration) {
    sums_.resize(static_cast<size_t>(b.E) * M_, 0.0);
    started_.resize(b.E, 0);
    bool wrote = false;
    for (int e = 0; e < b.E; ++e) {
      const rl::RolloutWindow w = rollout.Window(iteration - 1, e);
      double* sum = &sums_[static_cast<size_t>(e) * M_];
      if (w.first_step == 0) {
        std::fill(sum, sum + M_, 0.0);
        started_[e] = 1;
      }
      if (!started_[e]) continue;
      for (int t = 0; t < b.T; ++t)
        for (int m = 0; m < M_; ++m) sum[m] += b.reward[b.StepIndex(t, e, m)];
      if (!w.ends_episode()) continue;
      out_ << iteration << "," << w.episode << "," << e;
      for (int m = 0; m < M_; ++m) out_ << "," << sum[m];
      out_ << "\n";
      started_[e] = 0;
      wrote = true;
    }
    if (wrote) out_.flush();
  }

 private:
  int M_;
  std::ofstream out_;
  std::vector<double> sums_;      // E x M: each env's episode so far
  std::vector<uint8_t> started_;  // E: its episode's first step was seen
};

// One iteration's progress line.
void PrintIteration(int64_t iteration, double sps,
                    const std::vector<double>& reward, double critic_loss,
                    const std::vector<double>& kl,
                    const std::vector<double>& gus) {
  std::printf("iter %lld  samples/s %.0f  reward",
              static_cast<long long>(iteration), sps);
  for (double r : reward) std::printf(" %.1f", r);
  std::printf("  critic_loss %.4f  kl", critic_loss);
  for (double k : kl) std::printf(" %.4f", k);
  std::printf("  gus");
  for (double g : gus) std::printf(" %.2f", g);
  std::printf("\n");
  std::fflush(stdout);
}

// The training loop: collect, update, log, checkpoint. Returns the last
// iteration's mean episode reward per agent.
std::vector<double> Train(const TrainFlags& f, const Run& run,
                          rl::Learner* learner, rl::InProcessSource* source,
                          CurveCsv* csv, EpisodeCsv* episodes) {
  const int M = run.params.M;
  std::vector<double> last_reward;
  const int64_t start_iter = learner->iteration();
  const int64_t iterations =
      f.until > 0 ? f.until - start_iter : static_cast<int64_t>(f.iterations);
  for (int64_t it = start_iter; it < start_iter + iterations; ++it) {
    auto t0 = std::chrono::steady_clock::now();
    rl::RolloutBatch batch;
    Check(source->Collect(learner->iteration(), learner->version(), &batch), 1);
    if (episodes) {
      episodes->Add(batch, source->rollout(), it + 1);
    }
    if (!f.dump_path.empty() && it == start_iter)
      Check(rl::WriteBatchDump(batch, f.dump_path), 1);
    if (!f.dump_dir.empty())
      Check(rl::WriteBatchDump(batch, rl::BatchDumpPath(f.dump_dir, it)), 1);
    auto t1 = std::chrono::steady_clock::now();
    rl::UpdateStats st;
    Check(learner->Update(batch, &st), 1);
    auto t2 = std::chrono::steady_clock::now();
    const double collect_s = std::chrono::duration<double>(t1 - t0).count();
    const double update_s = std::chrono::duration<double>(t2 - t1).count();
    const int64_t env_steps = static_cast<int64_t>(batch.T) * batch.E;
    csv->Add(env_steps);
    const double sps = env_steps * M / (collect_s + update_s);
    last_reward = batch.MeanEpisodeReward();
    std::vector<double> rate(M, 0.0), kl(M, 0.0);
    for (size_t s = 0; s < batch.mean_rate.size(); ++s)
      rate[s % M] += batch.mean_rate[s];
    for (double& r : rate) r /= static_cast<double>(env_steps);
    for (const auto& a : st.agents) kl[a.agent] = a.kl;
    const std::vector<double> gus = batch.MeanPairedGus();
    PrintIteration(it + 1, sps, last_reward, st.critic_loss, kl, gus);
    csv->Row(
        it + 1, M, sps, collect_s, update_s, st.critic_loss,
        {last_reward, rate, kl, gus},
        static_cast<double>(env_steps) / static_cast<double>(run.params.T_max));
    if (!f.ckpt_path.empty() && f.ckpt_every > 0 &&
        (it + 1) % f.ckpt_every == 0) {
      Check(learner->Save(f.ckpt_path), 1);
    }
  }
  return last_reward;
}

// The run: what the flags ask for, after they were checked.
void RunTrain(const CLI::App& app, TrainFlags f) {
  const Run run = ResolveRun(app, f);
  CheckFlags(app, f, run);
  torch::set_num_threads(run.opts.threads);
  const genv::EnvParams& params = run.params;
  std::unique_ptr<rl::Learner> learner;
  Check(rl::Learner::Create(run.opts, params, run.seed, &learner));
  if (!f.resume_path.empty()) {
    const Status s = learner->Load(f.resume_path).WithContext("--resume");
    Check(s, s.code() == Status::Code::kInvalidArgument ? 2 : 1);
  }
  const bool best_response = app.count("--best-response") > 0;
  BestResponse b;
  if (best_response) SetUpBestResponse(f, run, learner.get(), &b);
  if (b.deviation) return ReportDeviation(b, learner.get(), params.M);
  const bool trains =
      !f.evaluate && !f.write_policy && !app.count("--bench-update");
  if (trains && !run.opts.imitate.empty() && f.resume_path.empty())
    ImitateBuiltin(run, learner.get());
  std::unique_ptr<rl::InProcessSource> source;
  {
    rl::InProcessSource::Options so;
    so.params = params;
    so.seed = run.seed;
    so.num_envs = run.opts.envs;
    so.rollout_steps = run.opts.rollout_steps;
    so.turn_groups = run.opts.turn_groups;
    so.turn_group_min = run.opts.turn_group_min;
    so.stagger = run.opts.stagger;
    so.builtin = b.builtin;
    Check(rl::InProcessSource::Create(so, learner->actors(), &source));
  }
  if (f.evaluate) return EvaluateCheckpoint(f, run, learner.get(), b.builtin);
  if (f.write_policy) {
    if (f.resume_path.empty())
      throw Failure{2, "--write-policy: needs --resume"};
    const std::string path = rl::PolicyFilePath(f.resume_path);
    Check(learner->SavePolicyFile(path), 1);
    std::printf("policy: %s\n", path.c_str());
    return;
  }
  if (app.count("--bench-update")) {
    if (f.bench_update < 1) throw Failure{2, "--bench-update: must be >= 1"};
    return BenchUpdate(learner.get(), source.get(), f.bench_update);
  }
  if (f.csv_path.empty()) {
    std::filesystem::create_directories("runs");
    f.csv_path = "runs/" + run.opts.algo + "-" + run.scenario + "-s" +
                 std::to_string(run.seed) + ".csv";
  }
  CurveCsv csv(f.csv_path, !f.resume_path.empty(), learner->iteration(),
               params.M);
  std::printf(
      "gamatr-train: algo=%s scenario=%s M=%d N=%d T_max=%d envs=%d "
      "rollout_steps=%d seed=%llu\n",
      run.opts.algo.c_str(), run.scenario.c_str(), params.M, params.N,
      params.T_max, run.opts.envs, rl::RolloutSteps(run.opts, params.T_max),
      static_cast<unsigned long long>(run.seed));
  std::unique_ptr<EpisodeCsv> episodes;
  if (!f.episodes_path.empty()) {
    episodes =
        std::make_unique<EpisodeCsv>(f.episodes_path, !f.resume_path.empty(),
                                     learner->iteration(), params.M);
  }
  const std::vector<double> last_reward =
      Train(f, run, learner.get(), source.get(), &csv, episodes.get());
  if (!f.ckpt_path.empty()) Check(learner->Save(f.ckpt_path), 1);
  std::printf("csv: %s\n", csv.path().c_str());
  if (!f.ckpt_path.empty())
    std::printf("checkpoint: %s\n", f.ckpt_path.c_str());
  std::printf("final_mean_episode_reward:");
  for (double r : last_reward) std::printf(" %.3f", r);
  std::printf("\n");
  if (!f.trace_path.empty()) {
    WriteTrace(f.trace_path, params, f.eval_seed, learner->actors(), b.builtin,
               f.trace_steps);
  }
  if (best_response) {
    PrintBestResponse(b.report, learner->actors(), b.builtin,
                      b.ref ? b.ref->actors() : learner->actors(),
                      b.base_builtin);
  }
}

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-train: in-process training of the six algorithms"};
  TrainFlags flags;
  AddFlags(app, &flags);
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  try {
    RunTrain(app, flags);
  } catch (const Failure& f) {
    std::fprintf(stderr, "gamatr-train: error: %s\n", f.msg.c_str());
    return f.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-train: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
