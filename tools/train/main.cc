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

#include "common/cli.h"
#include "common/csv_rows.h"
#include "common/paths.h"
#include "common/process.h"
#include "config/config.h"
#include "env/params.h"
#include "env/policies.h"
#include "rl/learner.h"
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
      "threads=%d\n",
      learner->options().algo.c_str(), batch.T * batch.E, batch.T, batch.E,
      torch::get_num_threads());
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

}  // namespace

int main(int argc, char** argv) {
  gamatr::TuneAllocator();
  CLI::App app{"gamatr-train: in-process training of the six algorithms"};
  std::string scenario = "paper-2x8", algo, config_path, csv_path, ckpt_path,
              resume_path;
  std::vector<std::string> sets;
  int iterations = 10, envs = 0, ckpt_every = 0;
  int64_t until = 0;
  uint64_t seed = 1;
  app.add_option("--scenario", scenario,
                 "preset: paper-2x8, paper-3x9, paper-4x16");
  app.add_option("--algo", algo,
                 "ippo, matr, hatrpo, graph-matr, attention-matr, ga-matr");
  app.add_option("--iterations", iterations, "training iterations");
  app.add_option("--until", until,
                 "train until this many iterations in all (with --resume: "
                 "those of the checkpoint count)");
  app.add_option("--seed", seed, "run seed");
  app.add_option("--envs", envs, "environments per iteration (train.envs)");
  app.add_option("--config", config_path,
                 "YAML config file (sections env, train)");
  app.add_option("--set", sets, "override: KEY=VALUE (env) or train.KEY=VALUE");
  app.add_option(
      "--csv", csv_path,
      "learning-curve CSV (default runs/<algo>-<scenario>-s<seed>.csv)");
  app.add_option("--checkpoint", ckpt_path,
                 "checkpoint file written at the end");
  app.add_option("--checkpoint-every", ckpt_every,
                 "also write the checkpoint every N iterations");
  app.add_option("--resume", resume_path, "continue from this checkpoint");
  std::string against;
  int br_uav = 0, eval_episodes = 8;
  uint64_t eval_seed = 1000003;
  app.add_option("--best-response", br_uav,
                 "train only this UAV (1..M) against --against, frozen");
  app.add_option("--against", against,
                 "the frozen others: a checkpoint or a built-in policy "
                 "(random, nearest, greedy, greedy-search)");
  std::string deviation_name, br_init = "own";
  app.add_option("--deviation", deviation_name,
                 "best response: play the UAV by this built-in policy "
                 "(random, nearest, greedy, greedy-search) instead of "
                 "training it, and report its gain");
  app.add_option("--br-init", br_init,
                 "best response: own (default; the --against checkpoint's "
                 "actor, or --resume's actor and critic) or fresh (a new "
                 "actor and critic)");
  app.add_option("--eval-episodes", eval_episodes,
                 "best response: evaluation episodes (default 8)");
  app.add_option("--eval-seed", eval_seed,
                 "best response and --trace: seed of the evaluation episodes");
  std::string trace_path;
  int trace_steps = 25;
  app.add_option("--trace", trace_path,
                 "after training, write the positions and pairing of the "
                 "last --trace-steps steps of one evaluation episode (CSV)");
  app.add_option("--trace-steps", trace_steps,
                 "steps in the --trace file (default 25; at most T_max)");
  bool evaluate = false;
  app.add_flag("--evaluate", evaluate,
               "evaluate the --resume checkpoint on --eval-episodes episodes "
               "of --eval-seed, sampled and deterministic, and exit");
  int bench_update = 0;
  app.add_option("--bench-update", bench_update,
                 "benchmark: time this many updates on one collected batch "
                 "and exit");
  std::string dump_path, dump_dir;
  app.add_option("--dump-first-batch", dump_path,
                 "write the first batch's obs and rewards");
  app.add_option("--dump-batches", dump_dir,
                 "write every batch's obs and rewards to DIR/batch-<iter>.bin");
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  try {
    gamatr::config::RunFlags rf;
    rf.config_path = config_path;
    rf.sets = sets;
    if (app.count("--scenario")) rf.scenario = scenario;
    rf.seed_given = app.count("--seed") > 0;
    rf.seed = seed;
    gamatr::config::ResolvedRun run;
    Check(gamatr::config::ResolveRun(rf, &run));
    gamatr::config::Config& cfg = run.config;
    scenario = run.scenario;
    seed = run.seed;
    genv::EnvParams params;
    Check(genv::MakeParams(scenario, cfg.sections["env"], &params));
    rl::TrainOptions opts;
    Check(rl::ApplyTrainOverrides(cfg.sections["train"], &opts));
    if (!algo.empty()) opts.algo = algo;
    if (envs > 0) opts.envs = envs;
    Check(opts.Validate());
    if (iterations < 1) throw Failure{2, "--iterations: must be >= 1"};
    if (app.count("--until") && until < 1)
      throw Failure{2, "--until: must be >= 1"};
    torch::set_num_threads(opts.threads);

    const bool best_response = app.count("--best-response") > 0;
    if (best_response && (br_uav < 1 || br_uav > params.M)) {
      throw Failure{2, "--best-response: must be a UAV in 1.." +
                           std::to_string(params.M) + " (got " +
                           std::to_string(br_uav) + ")"};
    }
    if (best_response != !against.empty()) {
      throw Failure{2, best_response ? "--against: needed by --best-response"
                                     : "--against: needs --best-response"};
    }
    if (eval_episodes < 1) throw Failure{2, "--eval-episodes: must be >= 1"};
    std::unique_ptr<genv::Policy> deviation;
    if (!deviation_name.empty()) {
      if (!best_response)
        throw Failure{2, "--deviation: needs --best-response"};
      if (!genv::MakeBuiltinPolicy(deviation_name, &deviation).ok()) {
        throw Failure{2,
                      "--deviation: must be a built-in policy (random, "
                      "nearest, greedy, greedy-search), got '" +
                          deviation_name + "'"};
      }
      if (!resume_path.empty())
        throw Failure{2, "--deviation: trains nothing; --resume has no use"};
    }
    if (br_init != "own" && br_init != "fresh")
      throw Failure{2,
                    "--br-init: must be own or fresh (got '" + br_init + "')"};
    if (app.count("--br-init") && !best_response)
      throw Failure{2, "--br-init: needs --best-response"};
    if (br_init == "fresh" && !resume_path.empty()) {
      throw Failure{2,
                    "--br-init: fresh starts a new actor and critic; "
                    "--resume has no use"};
    }
    if (trace_steps < 1) throw Failure{2, "--trace-steps: must be >= 1"};
    // Every file this run writes or reads, before any work.
    const std::pair<const char*, const std::string*> outputs[] = {
        {"--csv", &csv_path},
        {"--checkpoint", &ckpt_path},
        {"--trace", &trace_path},
        {"--dump-first-batch", &dump_path}};
    for (const auto& [flag, path] : outputs)
      if (!path->empty()) Check(gamatr::CheckWritableFile(flag, *path));
    if (!resume_path.empty())
      Check(gamatr::CheckReadableFile("--resume", resume_path));

    std::unique_ptr<rl::Learner> learner;
    Check(rl::Learner::Create(opts, params, seed, &learner));
    if (!resume_path.empty()) {
      const Status s = learner->Load(resume_path).WithContext("--resume");
      Check(s, s.code() == Status::Code::kInvalidArgument ? 2 : 1);
    }

    // Best response: the others play the checkpoint's actors or a built-in
    // policy, frozen; agent br starts from the checkpoint's actor.
    const int br = br_uav - 1;
    std::unique_ptr<genv::Policy> opponent;
    std::unique_ptr<rl::Learner> ref;
    std::vector<const genv::Policy*> builtin;
    if (best_response) {
      if (genv::MakeBuiltinPolicy(against, &opponent).ok()) {
        builtin.assign(params.M, opponent.get());
        builtin[br] = nullptr;
      } else {
        std::string ref_algo;
        Status s = rl::Learner::CheckpointAlgo(against, &ref_algo);
        if (!s.ok()) {
          throw Failure{2, "--against: '" + against +
                               "' is neither a built-in policy (random, "
                               "nearest, greedy, greedy-search) nor a "
                               "checkpoint: " +
                               s.message()};
        }
        rl::TrainOptions ro = opts;
        ro.algo = ref_algo;
        Check(rl::Learner::Create(ro, params, seed, &ref));
        Check(ref->Load(against).WithContext("--against"));
        for (int m = 0; m < params.M; ++m) {
          if (m == br && (!resume_path.empty() || br_init == "fresh")) continue;
          Check(learner->SetActorParameters(m, ref->ActorParameters(m)), 1);
        }
      }
      std::vector<bool> frozen(params.M, true);
      frozen[br] = false;
      Check(learner->SetFrozen(frozen));
    }
    BestResponseReport brr;
    brr.params = &params;
    brr.eval_seed = eval_seed;
    brr.eval_episodes = eval_episodes;
    brr.br = br;
    brr.against = against;
    brr.against_checkpoint = ref != nullptr;
    brr.kind =
        deviation ? "deviation " + deviation_name : "trained (" + br_init + ")";
    std::vector<const genv::Policy*> base_builtin;
    if (opponent) base_builtin.assign(params.M, opponent.get());
    if (deviation) {
      // The others as frozen (the checkpoint's actors or the built-in
      // policy), agent br by the deviation; nothing is trained.
      std::vector<const genv::Policy*> dev = builtin;
      if (dev.empty()) dev.assign(params.M, nullptr);
      dev[br] = deviation.get();
      PrintBestResponse(brr, learner->actors(), dev,
                        ref ? ref->actors() : learner->actors(), base_builtin);
      return 0;
    }
    std::unique_ptr<rl::InProcessSource> source;
    {
      rl::InProcessSource::Options so;
      so.params = params;
      so.seed = seed;
      so.num_envs = opts.envs;
      so.rollout_steps = opts.rollout_steps;
      so.turn_groups = opts.turn_groups;
      so.turn_group_min = opts.turn_group_min;
      so.builtin = builtin;
      Check(rl::InProcessSource::Create(so, learner->actors(), &source));
    }

    if (evaluate) {
      if (resume_path.empty()) throw Failure{2, "--evaluate: needs --resume"};
      for (const bool det : {false, true}) {
        rl::RolloutBatch b;
        const std::vector<double> r =
            Evaluate(params, eval_seed, eval_episodes, learner->actors(),
                     builtin, nullptr, det, &b);
        const char* mode = det ? "deterministic" : "sampled";
        std::printf("eval_%s:", mode);
        for (double v : r) std::printf(" %.1f", v);
        std::printf("\n");
        PrintOptionShares(b, mode);
      }
      return 0;
    }

    if (app.count("--bench-update")) {
      if (bench_update < 1) throw Failure{2, "--bench-update: must be >= 1"};
      BenchUpdate(learner.get(), source.get(), bench_update);
      return 0;
    }

    if (csv_path.empty()) {
      std::filesystem::create_directories("runs");
      csv_path = "runs/" + opts.algo + "-" + scenario + "-s" +
                 std::to_string(seed) + ".csv";
    }
    const bool append =
        !resume_path.empty() && std::filesystem::exists(csv_path);
    int64_t total_env_steps = 0;
    if (append) {
      // Rows past the checkpoint (a run killed between its CSV row and its
      // checkpoint) are dropped, so no iteration is recorded twice.
      total_env_steps = TrimCsv(csv_path, learner->iteration());
    }
    std::ofstream csv(csv_path, append ? std::ios::app : std::ios::trunc);
    if (!csv) throw Failure{1, csv_path + ": cannot open for writing"};
    if (!append) {
      csv << "iteration,env_steps,uav_steps,samples_per_s,collect_s,update_s,"
             "critic_loss";
      for (int m = 0; m < params.M; ++m) csv << ",reward_uav" << m + 1;
      for (int m = 0; m < params.M; ++m) csv << ",rate_mbps_uav" << m + 1;
      for (int m = 0; m < params.M; ++m) csv << ",kl_uav" << m + 1;
      for (int m = 0; m < params.M; ++m) csv << ",gus_uav" << m + 1;
      csv << "\n";
    }
    std::printf(
        "gamatr-train: algo=%s scenario=%s M=%d N=%d T_max=%d envs=%d "
        "rollout_steps=%d seed=%llu\n",
        opts.algo.c_str(), scenario.c_str(), params.M, params.N, params.T_max,
        opts.envs, rl::RolloutSteps(opts, params.T_max),
        static_cast<unsigned long long>(seed));
    std::vector<double> last_reward;
    const int64_t start_iter = learner->iteration();
    if (until > 0) iterations = static_cast<int>(until - start_iter);
    for (int64_t it = start_iter; it < start_iter + iterations; ++it) {
      auto t0 = std::chrono::steady_clock::now();
      rl::RolloutBatch batch;
      Check(source->Collect(learner->iteration(), learner->version(), &batch),
            1);
      if (!dump_path.empty() && it == start_iter) {
        Check(rl::WriteBatchDump(batch, dump_path), 1);
      }
      if (!dump_dir.empty()) {
        Check(rl::WriteBatchDump(batch, rl::BatchDumpPath(dump_dir, it)), 1);
      }
      auto t1 = std::chrono::steady_clock::now();
      rl::UpdateStats st;
      Check(learner->Update(batch, &st), 1);
      auto t2 = std::chrono::steady_clock::now();
      double collect_s = std::chrono::duration<double>(t1 - t0).count();
      double update_s = std::chrono::duration<double>(t2 - t1).count();
      const int64_t env_steps = static_cast<int64_t>(batch.T) * batch.E;
      total_env_steps += env_steps;
      const double sps = env_steps * params.M / (collect_s + update_s);
      last_reward = batch.MeanEpisodeReward();
      std::vector<double> rate(params.M, 0.0), kl(params.M, 0.0);
      for (size_t s = 0; s < batch.mean_rate.size(); ++s)
        rate[s % params.M] += batch.mean_rate[s];
      for (double& r : rate) r /= static_cast<double>(env_steps);
      for (const auto& a : st.agents) kl[a.agent] = a.kl;
      const std::vector<double> gus = batch.MeanPairedGus();
      std::printf("iter %lld  samples/s %.0f  reward",
                  static_cast<long long>(it + 1), sps);
      for (double r : last_reward) std::printf(" %.1f", r);
      std::printf("  critic_loss %.4f  kl", st.critic_loss);
      for (double k : kl) std::printf(" %.4f", k);
      std::printf("  gus");
      for (double g : gus) std::printf(" %.2f", g);
      std::printf("\n");
      std::fflush(stdout);
      csv << it + 1 << "," << total_env_steps << ","
          << total_env_steps * params.M << "," << sps << "," << collect_s << ","
          << update_s << "," << st.critic_loss;
      for (double r : last_reward) csv << "," << r;
      for (double r : rate) csv << "," << r;
      for (double k : kl) csv << "," << k;
      for (double g : gus) csv << "," << g;
      csv << "\n";
      csv.flush();
      if (!ckpt_path.empty() && ckpt_every > 0 && (it + 1) % ckpt_every == 0) {
        Check(learner->Save(ckpt_path), 1);
      }
    }
    if (!ckpt_path.empty()) Check(learner->Save(ckpt_path), 1);
    std::printf("csv: %s\n", csv_path.c_str());
    if (!ckpt_path.empty()) std::printf("checkpoint: %s\n", ckpt_path.c_str());
    std::printf("final_mean_episode_reward:");
    for (double r : last_reward) std::printf(" %.3f", r);
    std::printf("\n");
    if (!trace_path.empty()) {
      WriteTrace(trace_path, params, eval_seed, learner->actors(), builtin,
                 trace_steps);
    }
    if (best_response) {
      PrintBestResponse(brr, learner->actors(), builtin,
                        ref ? ref->actors() : learner->actors(), base_builtin);
    }
  } catch (const Failure& f) {
    std::fprintf(stderr, "gamatr-train: error: %s\n", f.msg.c_str());
    return f.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-train: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
