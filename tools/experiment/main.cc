// gamatr-experiment: the paper's experiment grid in one command.
//
//   run    scenarios x algorithms x seeds, in-process trainers (gamatr-train)
//          N at a time, or with --distributed W each over the launcher's
//          process set (deploy/gamatr-launch, W rollout workers), plus the
//          built-in policies as references (gamatr-env rollout).
//          Resumable: a rerun skips finished runs and resumes a killed one
//          from its checkpoint. One progress line with an ETA covers the
//          grid.
//   report the final reward per UAV and algorithm as mean +- 95 % CI over
//          seeds (Markdown and CSV), the built-in policies as reference
//          rows; reward curves, box plots and trajectory figures; with
//          --exploitability, a best response to every run and agent
//          (gamatr-train --best-response) and the NE-gap table; with
//          --evaluate, every run's checkpoint and every built-in policy on
//          the same evaluation episodes, and their normalised scores.
//
// The layout of DIR is in grid.h.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bus/domain.h"
#include "common/cli.h"
#include "common/paths.h"
#include "common/process.h"
#include "common/stats.h"
#include "config/config.h"
#include "finals.h"
#include "grid.h"
#include "jobs.h"
#include "plots.h"
#include "robust.h"

namespace fs = std::filesystem;
using gamatr::Status;
using namespace gamatr::experiment;  // NOLINT: this tool's own units

namespace {

using gamatr::tool::Check;
using gamatr::tool::Failure;

// A distributed grid's runs use kDomains DDS domains from --domain-base, in
// turn.
constexpr int kDomains = 80;
constexpr int kMaxDomainId = static_cast<int>(gamatr::bus::kMaxDomainId);

struct RunOptions {
  int jobs = 2;
  std::string bin;        // gamatr-train, gamatr-env (and the services)
  std::string launcher;   // deploy/gamatr-launch, for a distributed grid
  int domain_base = 150;  // distributed run k: DDS domain base + k % kDomains
};

void AppendSets(const Grid& g, std::vector<std::string>* argv) {
  for (const auto& s : g.sets) {
    argv->push_back("--set");
    argv->push_back(s);
  }
}

Job PolicyJob(const Grid& g, const std::string& dir,
              const std::string& scenario, const std::string& policy,
              uint64_t seed, const RunOptions& o) {
  Job j;
  j.dir = dir;
  j.log = dir + "/rollout.txt";
  j.append_log = false;
  j.counted = false;
  j.argv = {o.bin + "/gamatr-env",
            "rollout",
            "--scenario",
            scenario,
            "--policy",
            policy,
            "--episodes",
            "20",
            "--envs",
            "4",
            "--seed",
            std::to_string(seed)};
  AppendSets(g, &j.argv);
  return j;
}

// An in-process trainer, resumed from its checkpoint if it has one.
Job TrainJob(const Grid& g, const std::string& dir, const std::string& scenario,
             const std::string& algo, uint64_t seed, const ScenarioPlan& plan,
             const RunOptions& o) {
  Job j;
  j.dir = dir;
  j.log = dir + "/train.log";
  j.curve = dir + "/train.csv";
  j.rows = plan.iterations;
  const std::string ckpt = dir + "/ckpt.pt";
  j.argv = {o.bin + "/gamatr-train", "--scenario", scenario, "--algo", algo,
            "--seed", std::to_string(seed), "--envs", std::to_string(g.envs),
            "--iterations", "1", "--until", std::to_string(plan.iterations),
            "--csv", j.curve, "--checkpoint", ckpt, "--checkpoint-every",
            // About 100 checkpoints per run: a killed run loses at most
            // 1 % of its iterations.
            std::to_string(std::max<int64_t>(1, plan.iterations / 100)),
            "--trace", dir + "/trace.csv", "--episodes-csv",
            dir + "/episodes.csv"};
  if (fs::exists(ckpt)) {
    j.argv.push_back("--resume");
    j.argv.push_back(ckpt);
  }
  AppendSets(g, &j.argv);
  return j;
}

// One run over the launcher's process set: g.workers rollout workers of M
// sims, each sim stepping envs / workers envs; resumed with --resume.
Job LaunchJob(const Grid& g, const std::string& dir,
              const std::string& scenario, const std::string& algo,
              uint64_t seed, const ScenarioPlan& plan, int index,
              const RunOptions& o) {
  Job j;
  j.dir = dir;
  j.log = dir + "/train.log";
  j.curve = CurvePath(g, dir);
  j.rows = plan.iterations;
  j.env = {"GAMATR_BIN=" + o.bin};
  const std::string run = dir + "/launch";
  if (fs::exists(run + "/launch.args")) {
    j.argv = {o.launcher, "--resume", run};
    return j;
  }
  j.argv = {o.launcher, "--algo", algo, "--scenario", scenario, "--seed",
            std::to_string(seed), "--workers", std::to_string(g.workers),
            "--envs", std::to_string(g.envs / g.workers), "--iterations",
            std::to_string(plan.iterations), "--run-dir", run,
            // A DDS domain of its own per concurrent run; any HTTP port.
            "--domain", std::to_string(o.domain_base + index % kDomains),
            "--http-port", "0"};
  AppendSets(g, &j.argv);
  return j;
}

void CheckSameGrid(const Grid& g, const std::string& out) {
  fs::create_directories(out);
  const std::string grid_path = out + "/grid.txt";
  if (fs::exists(grid_path)) {
    std::string text;
    if (!gamatr::ReadFileToString(grid_path, &text).ok())
      throw Failure{2, "--out: " + grid_path + " cannot be read"};
    if (text == g.Text()) return;
    const Grid old = Grid::Parse(text, grid_path);
    if (!g.Extends(old)) {
      throw Failure{2, "--out: " + out +
                           " holds another grid (see grid.txt); name the "
                           "same grid to resume it, one with more "
                           "scenarios, algorithms or seeds to extend it, or "
                           "another --out"};
    }
    std::printf("grid: extending %s (its runs are kept)\n", out.c_str());
  }
  std::ofstream o(grid_path);
  o << g.Text();
  if (!o) throw Failure{1, grid_path + ": cannot write"};
}

// The jobs a grid has left to do, with the iterations of all its runs and
// the runs finished before.
struct GridPlan {
  std::vector<Job> todo;
  int64_t total_iters = 0;
  int skipped = 0;
};

GridPlan PlanJobs(const Grid& g, const std::string& out, const RunOptions& o) {
  GridPlan p;
  int index = 0;
  // Seed by seed, so that a grid stopped part-way holds whole seeds; the
  // costliest runs of a seed first; the built-in policies' short
  // evaluations last, where they fill the cores the last runs leave.
  const std::vector<std::string> algos = CostliestFirst(g.algos);
  for (const auto& scenario : g.scenarios) {
    const ScenarioPlan plan = Plan(g, scenario);
    for (uint64_t seed : g.seeds) {
      for (const auto& algo : algos) {
        const std::string dir = RunDir(out, scenario, algo, seed);
        p.total_iters += plan.iterations;
        if (fs::exists(dir + "/done")) {
          ++p.skipped;
          continue;
        }
        fs::create_directories(dir);
        p.todo.push_back(
            g.workers > 0
                ? LaunchJob(g, dir, scenario, algo, seed, plan, index++, o)
                : TrainJob(g, dir, scenario, algo, seed, plan, o));
      }
    }
  }
  for (const auto& scenario : g.scenarios) {
    for (const auto& policy : kPolicies) {
      for (uint64_t seed : g.seeds) {
        const std::string dir = RunDir(out, scenario, policy, seed);
        if (fs::exists(dir + "/done")) continue;
        fs::create_directories(dir);
        p.todo.push_back(PolicyJob(g, dir, scenario, policy, seed, o));
      }
    }
  }
  return p;
}

// The training iterations the grid's runs have logged so far.
int64_t DoneIterations(const Grid& g, const std::string& out) {
  int64_t n = 0;
  for (const auto& scenario : g.scenarios) {
    const ScenarioPlan plan = Plan(g, scenario);
    for (const auto& algo : g.algos)
      for (uint64_t seed : g.seeds)
        n += std::min<int64_t>(
            plan.iterations,
            CsvRows(CurvePath(g, RunDir(out, scenario, algo, seed))));
  }
  return n;
}

int RunGrid(const Grid& g, const std::string& out, const RunOptions& o) {
  CheckSameGrid(g, out);
  GridPlan p = PlanJobs(g, out, o);
  std::vector<Job>& todo = p.todo;
  const int64_t total_iters = p.total_iters;
  const int skipped = p.skipped;
  auto done_iters = [&] { return DoneIterations(g, out); };
  const int runs_total =
      static_cast<int>(g.scenarios.size() * g.algos.size() * g.seeds.size());
  std::printf(
      "gamatr-experiment: %d runs (%d finished before), %zu jobs to do, %d at "
      "a time, %s, out %s\n",
      runs_total, skipped, todo.size(), o.jobs,
      g.workers > 0 ? "distributed" : "in-process", out.c_str());
  std::fflush(stdout);
  const int64_t iters0 = done_iters();
  const RunStats st =
      RunJobs(&todo, o.jobs, [&](double el, int running, int finished) {
        const int64_t it = done_iters();
        const double f =
            total_iters > 0 ? static_cast<double>(it) / total_iters : 1.0;
        const double rate = (it - iters0) / std::max(el, 1e-9);
        const double eta = rate > 0 ? (total_iters - it) / rate : -1;
        std::printf(
            "grid: %d/%d runs done, %d running, %.1f%% of iterations, "
            "elapsed %s, ETA %s\n",
            skipped + finished, runs_total, running, 100 * f, Hms(el).c_str(),
            Hms(eta).c_str());
        std::fflush(stdout);
      });
  if (st.stopped) {
    std::printf("gamatr-experiment: stopped; run it again to resume\n");
    return 130;
  }
  std::printf("gamatr-experiment: %d/%d runs done, %d failed\n",
              skipped + st.finished, runs_total, st.failed);
  return st.failed ? 1 : 0;
}

// ---- report -----------------------------------------------------------------

// Mean and CI of the finite values only (n counts those).
gamatr::MeanCi FiniteMeanCi(const std::vector<double>& v) {
  std::vector<double> x;
  for (double d : v)
    if (std::isfinite(d)) x.push_back(d);
  return gamatr::MeanWithCi95(x);
}

// The iterations that hold the last 20 episodes of every run (at least 5):
// 5 iterations of whole episodes in 4 envs, 50 of 100-step windows.
int DefaultLast(const ScenarioPlan& plan) {
  return IterationsOfEpisodes(plan, 20);
}

void Table(const Grid& g, const std::string& out, const std::string& scenario,
           const ScenarioPlan& plan, int last) {
  const int M = plan.params.M;
  std::ostringstream md, csv;
  md << "Final mean episode reward per UAV, " << scenario << " (" << g.episodes
     << " episodes per run, mean over the last " << last
     << " iterations; built-in policies: 20 episodes), mean ± 95 % CI over "
        "seeds; n: seeds found. GUs: GUs paired per step.\n\n| method | n |";
  csv << "method,n";
  for (int m = 1; m <= M; ++m) {
    md << " UAV " << m << " |";
    csv << ",reward_uav" << m << ",reward_uav" << m << "_ci95";
  }
  md << " sum |";
  csv << ",reward_sum,reward_sum_ci95";
  for (int m = 1; m <= M; ++m) {
    md << " GUs " << m << " |";
    csv << ",gus_uav" << m << ",gus_uav" << m << "_ci95";
  }
  md << "\n|---|---|";
  for (int i = 0; i < 2 * M + 1; ++i) md << "---|";
  md << "\n";
  csv << "\n";
  std::vector<std::string> methods = kPolicies;
  methods.insert(methods.end(), g.algos.begin(), g.algos.end());
  for (const auto& method : methods) {
    std::vector<std::vector<double>> r(M), gu(M);
    std::vector<double> sum;
    for (const Final& f : FinalsOf(g, out, scenario, method, M, last)) {
      double s = 0;
      for (int m = 0; m < M; ++m) {
        r[m].push_back(f.reward[m]);
        gu[m].push_back(f.gus[m]);
        s += f.reward[m];
      }
      sum.push_back(s);
    }
    const int n = static_cast<int>(sum.size());
    md << "| " << method << " | " << n << " |";
    csv << method << "," << n;
    for (int m = 0; m < M; ++m) {
      const gamatr::MeanCi c = gamatr::MeanWithCi95(r[m]);
      md << " " << Cell(c, 1) << " |";
      csv << "," << c.mean << "," << c.half_width;
    }
    const gamatr::MeanCi cs = gamatr::MeanWithCi95(sum);
    md << " " << Cell(cs, 1) << " |";
    csv << "," << cs.mean << "," << cs.half_width;
    for (int m = 0; m < M; ++m) {
      const gamatr::MeanCi c = FiniteMeanCi(gu[m]);
      md << " " << Cell(c, 2) << " |";
      csv << "," << c.mean << "," << c.half_width;
    }
    md << "\n";
    csv << "\n";
  }
  const std::string base = out + "/report/table-" + scenario;
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();
  std::cout << md.str() << "\n";
}

// --evaluate: every run's final policy and every built-in policy on the
// same `episodes` evaluation episodes. 32 by default: at 8 the last
// mover's normalised IQM moved by up to 0.026 against 32 on the same runs
// (docs/benchmarks.md, "The final policies on the same evaluation
// episodes").
struct EvalOptions {
  bool enabled = false;
  int episodes = 32;
};

struct BrOptions {
  bool enabled = false;
  // The best-response learner: "own" continues the run's own algorithm from
  // its checkpoint (actor, critic and schedule), the others frozen; an
  // algorithm name starts that learner from the run's actor with a fresh
  // critic.
  std::string algo = "own";
  int episodes = 100;  // its budget, episodes of T_max steps
  int eval_episodes = 8;
  // Which responses: own (the learner above from the run's actor), fresh
  // (the same learner from a new actor and critic), deviations (each
  // built-in policy, untrained).
  std::vector<std::string> kinds = {"own", "deviations"};
  // The algorithms whose runs get responses and NE-gap rows; empty: all of
  // the grid's.
  std::vector<std::string> of;
  bool Responds(const std::string& algo) const {
    return of.empty() || std::find(of.begin(), of.end(), algo) != of.end();
  }
};

// One kind of response to a run's agent m: its directory run/<dir>-uav<m>
// and the gamatr-train flags that make it.
struct BrKind {
  std::string name;  // own, fresh, or a built-in policy
  std::string dir;   // br (own, for older grids), br-fresh, dev-<policy>
  bool trained = true;
};

std::vector<BrKind> BrKinds(const BrOptions& br) {
  std::vector<BrKind> out;
  for (const auto& k : br.kinds) {
    if (k == "own") out.push_back({"own", "br", true});
    if (k == "fresh") out.push_back({"fresh", "br-fresh", true});
    if (k == "deviations") {
      for (const auto& p : kPolicies) out.push_back({p, "dev-" + p, false});
    }
  }
  return out;
}

std::string BrDir(const std::string& run, const BrKind& k, int m) {
  return run + "/" + k.dir + "-uav" + std::to_string(m);
}

// The evaluation episodes of a finished response's log (its best_response
// line); 0 if it has none.
int BrEvalEpisodes(const std::string& log) {
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("best_response: ", 0) != 0) continue;
    const size_t at = line.rfind(" (");
    int n = 0;
    if (at != std::string::npos &&
        std::sscanf(line.c_str() + at, " (%d episodes", &n) == 1)
      return n;
  }
  return 0;
}

// The job of response kind `k` to agent m of `run`; an empty dir if it is
// done already on br.eval_episodes evaluation episodes (one done on
// another number is made again).
Job BrJob(const Grid& g, const std::string& run, const std::string& scenario,
          const std::string& algo, uint64_t seed, int m, const BrKind& k,
          const ScenarioPlan& plan, const BrOptions& br, const RunOptions& o) {
  Job j;
  const std::string dir = BrDir(run, k, m);
  if (fs::exists(dir + "/done")) {
    if (BrEvalEpisodes(dir + "/train.log") == br.eval_episodes) return j;
    fs::remove(dir + "/done");
  }
  j.dir = dir;
  fs::create_directories(j.dir);
  fs::remove(j.dir + "/train.csv");
  j.log = j.dir + "/train.log";
  j.append_log = false;
  j.argv = {o.bin + "/gamatr-train",
            "--scenario",
            scenario,
            "--algo",
            br.algo == "own" ? algo : br.algo,
            "--seed",
            std::to_string(seed),
            "--envs",
            std::to_string(g.envs),
            "--best-response",
            std::to_string(m),
            "--against",
            CheckpointPath(g, run),
            "--eval-episodes",
            std::to_string(br.eval_episodes)};
  if (!k.trained) {
    j.argv.push_back("--deviation");
    j.argv.push_back(k.name);
  } else {
    j.curve = j.dir + "/train.csv";
    j.rows = plan.iterations;
    for (const std::string& a :
         {std::string("--iterations"), std::to_string(plan.iterations),
          std::string("--csv"), j.curve})
      j.argv.push_back(a);
    if (k.name == "fresh") {
      j.argv.push_back("--br-init");
      j.argv.push_back("fresh");
    } else if (br.algo == "own") {
      j.argv.push_back("--resume");
      j.argv.push_back(CheckpointPath(g, run));
    }
  }
  AppendSets(g, &j.argv);
  return j;
}

// Runs the report's jobs `parallel` at a time, printing "<what>: k/n done,
// elapsed hh:mm:ss" as they end; the exit code: 130 if stopped by a signal,
// 1 if any failed, else 0.
int RunCounted(std::vector<Job>* todo, int parallel, const char* what) {
  const size_t total = todo->size();
  const RunStats st = RunJobs(todo, parallel, [&](double el, int, int done) {
    std::printf("%s: %d/%zu done, elapsed %s\n", what, done, total,
                Hms(el).c_str());
    std::fflush(stdout);
  });
  if (st.stopped) return 130;
  return st.failed ? 1 : 0;
}

// Best responses of every kind to every finished run, agent by agent
// (BrDir, started over if killed), `parallel` at a time.
int RunBestResponses(const Grid& g, const std::string& out, const BrOptions& br,
                     const RunOptions& o) {
  std::vector<Job> todo;
  for (const auto& scenario : g.scenarios) {
    Grid one = g;
    one.episodes = br.episodes;
    const ScenarioPlan plan = Plan(one, scenario);
    for (const auto& algo : g.algos) {
      if (!br.Responds(algo)) continue;
      for (uint64_t seed : g.seeds) {
        const std::string run = RunDir(out, scenario, algo, seed);
        if (!fs::exists(run + "/done")) continue;
        for (int m = 1; m <= plan.params.M; ++m) {
          for (const BrKind& k : BrKinds(br))
            todo.push_back(
                BrJob(g, run, scenario, algo, seed, m, k, plan, br, o));
        }
      }
    }
  }
  todo.erase(std::remove_if(todo.begin(), todo.end(),
                            [](const Job& j) { return j.dir.empty(); }),
             todo.end());
  if (todo.empty()) return 0;
  const size_t trained = std::count_if(
      todo.begin(), todo.end(), [](const Job& j) { return !j.curve.empty(); });
  std::printf(
      "exploitability: %zu responses (%zu trained: %s, %d episodes each; %zu "
      "built-in deviations)\n",
      todo.size(), trained, br.algo.c_str(), br.episodes,
      todo.size() - trained);
  return RunCounted(&todo, o.jobs, "exploitability");
}

// --evaluate: every built-in policy on `episodes` evaluation episodes
// (gamatr-env rollout of rl::kEvalSeed, one per scenario) and every
// finished run's final checkpoint on the same episodes (gamatr-train
// --evaluate: sampled and deterministic); those done already are skipped.
int RunEvaluations(const Grid& g, const std::string& out, int episodes,
                   const RunOptions& o) {
  const std::string seed = std::to_string(gamatr::rl::kEvalSeed);
  const std::string n = std::to_string(episodes);
  std::vector<Job> todo;
  auto add = [&](const std::string& dir, const std::string& log,
                 std::vector<std::string> argv) {
    if (fs::exists(dir + "/done")) return;
    fs::create_directories(dir);
    Job j;
    j.dir = dir;
    j.log = dir + "/" + log;
    j.append_log = false;
    j.argv = std::move(argv);
    AppendSets(g, &j.argv);
    todo.push_back(std::move(j));
  };
  for (const auto& scenario : g.scenarios) {
    for (const auto& p : kPolicies) {
      add(PolicyEvalDir(out, scenario, p, episodes), "rollout.txt",
          {o.bin + "/gamatr-env", "rollout", "--scenario", scenario, "--policy",
           p, "--episodes", n, "--envs", n, "--seed", seed});
    }
    for (const auto& algo : g.algos) {
      for (uint64_t s : g.seeds) {
        const std::string run = RunDir(out, scenario, algo, s);
        if (!fs::exists(run + "/done")) continue;
        add(RunEvalDir(run, episodes), "eval.txt",
            {o.bin + "/gamatr-train", "--scenario", scenario, "--algo", algo,
             "--seed", std::to_string(s), "--envs", std::to_string(g.envs),
             "--resume", CheckpointPath(g, run), "--evaluate",
             "--eval-episodes", n, "--eval-seed", seed});
      }
    }
  }
  if (todo.empty()) return 0;
  std::printf("evaluation: %zu evaluations of %d episodes (seed %s)\n",
              todo.size(), episodes, seed.c_str());
  return RunCounted(&todo, o.jobs, "evaluation");
}

struct BrResult {
  double gain = 0, fraction = 0, with_br = 0, base = 0;
};

bool ReadBestResponse(const std::string& log, BrResult* r) {
  std::ifstream in(log);
  int seen = 0;
  for (std::string line; std::getline(in, line);) {
    int k = 0;
    char against[512];
    if (std::sscanf(line.c_str(),
                    "best_response: uav %d against %511s %lf under the best "
                    "response, %lf",
                    &k, against, &r->with_br, &r->base) == 4)
      ++seen;
    if (std::sscanf(line.c_str(), "best_response_gain: %lf", &r->gain) == 1)
      ++seen;
    if (std::sscanf(line.c_str(), "best_response_gain_fraction: %lf",
                    &r->fraction) == 1)
      ++seen;
  }
  return seen == 3;
}

// One run's row of the NE-gap table: per agent, the G % of each trained
// kind, of the best deviation (if devs) and the largest (*row), and the
// NashConv % (*nashconv). False if a response of the run is not done.
bool ExploitabilityRow(const std::string& run, const std::vector<BrKind>& kinds,
                       int M, bool devs, std::vector<std::vector<double>>* row,
                       double* nashconv) {
  row->assign(M, {});
  double conv = 0, total = 0;
  for (int m = 0; m < M; ++m) {
    double dev = -INFINITY, best = 0, base = 0;
    for (const BrKind& k : kinds) {
      BrResult r;
      const std::string d = BrDir(run, k, m + 1);
      if (!fs::exists(d + "/done") || !ReadBestResponse(d + "/train.log", &r))
        return false;
      base = r.base;
      best = std::max(best, r.fraction);
      if (k.trained) {
        (*row)[m].push_back(100 * r.fraction);
      } else {
        dev = std::max(dev, r.fraction);
      }
    }
    std::vector<double>& g = (*row)[m];
    if (devs) g.push_back(100 * dev);
    g.push_back(*std::max_element(g.begin(), g.end()));
    conv += best * std::abs(base);
    total += base;
  }
  *nashconv = total != 0 ? 100 * conv / std::abs(total) : 0;
  return true;
}

// report/exploitability-<scenario>.{md,csv}: per algorithm and agent, the
// gain G of each kind of response over the run's own policy as a share of
// the agent's reward under that policy (the trained ones, the best built-in
// deviation) and the largest, and the NashConv of the profile: the sum over
// agents of the largest gain (at least 0: not deviating is a response) as a
// share of the summed reward; mean +- 95 % CI over the seeds that have every
// response.
void ExploitabilityTable(const Grid& g, const std::string& out,
                         const std::string& scenario, int M,
                         const BrOptions& br) {
  const std::vector<BrKind> kinds = BrKinds(br);
  std::vector<std::string> cols;  // per agent: trained kinds, "dev", "max"
  for (const BrKind& k : kinds)
    if (k.trained) cols.push_back(k.name);
  const bool devs = std::any_of(kinds.begin(), kinds.end(),
                                [](const BrKind& k) { return !k.trained; });
  if (devs) cols.push_back("dev");
  cols.push_back("max");
  std::ostringstream md, csv;
  md << "NE gap, " << scenario << ": responses of one UAV, the others "
     << "frozen at the run's final policies (own: "
     << (br.algo == "own" ? "the run's algorithm resumed from its checkpoint"
                          : br.algo + " from the run's actor")
     << ", fresh: from a new actor and critic, " << br.episodes
     << " episodes each; dev: the best built-in policy, untrained); G % = "
     << "its mean episode reward minus the run's policy's, over the latter ("
     << br.eval_episodes << " evaluation episodes); max: the largest; "
     << "NashConv % = the sum over UAVs of max(0, the largest G) over the "
     << "summed reward; mean ± 95 % CI over seeds.\n\n| algo | n |";
  csv << "algo,n";
  for (int m = 1; m <= M; ++m) {
    for (const auto& c : cols) {
      md << " UAV " << m << " " << c << " G % |";
      csv << ",uav" << m << "_" << c << ",uav" << m << "_" << c << "_ci95";
    }
  }
  md << " NashConv % |\n|---|---|";
  csv << ",nashconv,nashconv_ci95\n";
  for (size_t i = 0; i < M * cols.size() + 1; ++i) md << "---|";
  md << "\n";
  for (const auto& algo : g.algos) {
    if (!br.Responds(algo)) continue;
    std::vector<std::vector<double>> pct(M * cols.size());
    std::vector<double> nashconv;
    for (uint64_t seed : g.seeds) {
      std::vector<std::vector<double>> row;
      double conv = 0;
      if (!ExploitabilityRow(RunDir(out, scenario, algo, seed), kinds, M, devs,
                             &row, &conv))
        continue;
      for (int m = 0; m < M; ++m)
        for (size_t c = 0; c < cols.size(); ++c)
          pct[m * cols.size() + c].push_back(row[m][c]);
      nashconv.push_back(conv);
    }
    md << "| " << algo << " | " << nashconv.size() << " |";
    csv << algo << "," << nashconv.size();
    for (const auto& v : pct) {
      const gamatr::MeanCi c = gamatr::MeanWithCi95(v);
      md << " " << Cell(c, 1) << " |";
      csv << "," << c.mean << "," << c.half_width;
    }
    const gamatr::MeanCi c = gamatr::MeanWithCi95(nashconv);
    md << " " << Cell(c, 1) << " |\n";
    csv << "," << c.mean << "," << c.half_width << "\n";
  }
  const std::string base = out + "/report/exploitability-" + scenario;
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();
  std::cout << md.str() << "\n";
}

// last_arg: iterations averaged per run; 0: DefaultLast.
int Report(const std::string& out, int last_arg, const EvalOptions& ev,
           const BrOptions& br, const RunOptions& o) {
  const std::string grid_path = out + "/grid.txt";
  std::string text;
  if (!gamatr::ReadFileToString(grid_path, &text).ok())
    throw Failure{2, "DIR: " + grid_path + " not found"};
  const Grid g = Grid::Parse(text, grid_path);
  for (const auto& a : br.of) {
    if (std::find(g.algos.begin(), g.algos.end(), a) == g.algos.end())
      throw Failure{2, "--br-of: '" + a + "' is not one of the grid's " +
                           "algorithms (" + grid_path + ")"};
  }
  fs::create_directories(out + "/report");
  if (ev.enabled) {
    const int rc = RunEvaluations(g, out, ev.episodes, o);
    if (rc != 0) return rc;
  }
  if (br.enabled) {
    const int rc = RunBestResponses(g, out, br, o);
    if (rc != 0) return rc;
  }
  for (const auto& scenario : g.scenarios) {
    const ScenarioPlan plan = Plan(g, scenario);
    Table(g, out, scenario, plan, last_arg > 0 ? last_arg : DefaultLast(plan));
    if (br.enabled) ExploitabilityTable(g, out, scenario, plan.params.M, br);
    Check(PlotCurves(g, out, scenario, plan), 1);
    Check(PlotBoxes(g, out, scenario, plan), 1);
    std::vector<std::string> files = {
        "table-" + scenario + ".md", "table-" + scenario + ".csv",
        "curves-" + scenario + ".png", "box-" + scenario + ".png"};
    if (br.enabled) files.push_back("exploitability-" + scenario + ".md");
    Check(RobustReport(g, out, scenario, plan.params.M,
                       last_arg > 0 ? last_arg : DefaultLast(plan), &files),
          1);
    if (ev.enabled) {
      Check(EvaluationReport(g, out, scenario, plan.params.M, ev.episodes,
                             &files),
            1);
    }
    for (const auto& algo : g.algos) {
      bool drawn = false;
      Check(PlotTrajectory(g, out, scenario, algo, &drawn), 1);
      if (drawn)
        files.push_back("trajectory-" + scenario + "-" + algo + ".png");
    }
    std::string list;
    for (const auto& f : files) list += (list.empty() ? "" : ", ") + f;
    std::printf("report: %s/report/: %s\n\n", out.c_str(), list.c_str());
  }
  return 0;
}

std::string SelfDir(const char* argv0) {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) p = fs::absolute(argv0);
  return p.parent_path().string();
}

// `run`'s flags.
struct GridFlags {
  std::string scenarios = "paper-2x8", algos = "all", seeds = "1-5", out;
  int episodes = 1000, envs = gamatr::rl::kDefaultEnvs, workers = 0;
  std::vector<std::string> sets;
};

// The grid `run` asks for, checked (usage errors exit 2); fills the
// launcher's default for a distributed grid.
Grid GridOf(const GridFlags& f, bool distributed, RunOptions* ro) {
  Grid g;
  g.scenarios = SplitComma(f.scenarios);
  g.algos = f.algos == "all" ? kAlgos : SplitComma(f.algos);
  for (const auto& a : g.algos) {
    if (std::find(kAlgos.begin(), kAlgos.end(), a) == kAlgos.end())
      throw Failure{2, "--algos: unknown '" + a + "'"};
  }
  g.seeds = ParseSeeds(f.seeds);
  if (f.episodes < 1) throw Failure{2, "--episodes: must be >= 1"};
  if (f.envs < 1) throw Failure{2, "--envs: must be >= 1"};
  if (distributed) {
    if (f.workers < 1 || f.envs % f.workers != 0) {
      throw Failure{2, "--distributed: must be >= 1 and divide --envs (" +
                           std::to_string(f.envs) + ")"};
    }
    if (ro->domain_base < 0 || ro->domain_base + kDomains - 1 > kMaxDomainId)
      throw Failure{2, "--domain-base: must be in 0.." +
                           std::to_string(kMaxDomainId - kDomains + 1)};
    if (ro->launcher.empty())
      ro->launcher = ro->bin + "/../../deploy/gamatr-launch";
    if (access(ro->launcher.c_str(), X_OK) != 0)
      throw Failure{2, "--launcher: " + ro->launcher + " not executable"};
  }
  g.episodes = f.episodes;
  g.envs = f.envs;
  g.workers = f.workers;
  g.sets = f.sets;
  gamatr::config::Config given;
  for (const auto& s : f.sets) Check(gamatr::config::ApplySetFlag(s, &given));
  if (!given.sections["train"].count("rollout_steps")) {
    g.sets.push_back("train.rollout_steps=" +
                     std::to_string(gamatr::rl::kDefaultRolloutSteps));
  }
  for (const auto& s : g.scenarios) Plan(g, s);  // validates early
  return g;
}

// `report`'s best-response flags, checked (usage errors exit 2).
void CheckReportFlags(const std::string& kinds, const std::string& of,
                      bool last_given, int last, bool eval_episodes_given,
                      const EvalOptions& ev, BrOptions* br) {
  if (last_given && last < 1) throw Failure{2, "--last: must be >= 1"};
  if (ev.episodes < 1) throw Failure{2, "--evaluate-episodes: must be >= 1"};
  if (eval_episodes_given && !ev.enabled)
    throw Failure{2, "--evaluate-episodes: needs --evaluate"};
  br->of = SplitComma(of);
  if (!br->of.empty() && !br->enabled)
    throw Failure{2, "--br-of: needs --exploitability"};
  if (br->episodes < 1) throw Failure{2, "--br-episodes: must be >= 1"};
  br->kinds = SplitComma(kinds);
  for (const auto& k : br->kinds) {
    if (k != "own" && k != "fresh" && k != "deviations") {
      throw Failure{2,
                    "--br-kinds: unknown '" + k + "' (own, fresh, deviations)"};
    }
  }
  if (br->kinds.empty()) throw Failure{2, "--br-kinds: names no response"};
  if (br->eval_episodes < 1) throw Failure{2, "--eval-episodes: must be >= 1"};
  if (br->algo != "own" &&
      std::find(kAlgos.begin(), kAlgos.end(), br->algo) == kAlgos.end())
    throw Failure{2, "--br-algo: unknown '" + br->algo + "'"};
}

void AddRunFlags(CLI::App* run, GridFlags* f, RunOptions* ro) {
  run->add_option("--scenarios", f->scenarios, "comma-separated presets");
  run->add_option("--algos", f->algos, "comma-separated algorithms, or all");
  run->add_option("--seeds", f->seeds, "seeds: 1-5 or 1,3,7");
  run->add_option("--episodes", f->episodes, "episodes of T_max steps per run");
  run->add_option("--envs", f->envs,
                  "envs per iteration, in all (default " +
                      std::to_string(gamatr::rl::kDefaultEnvs) + ")");
  run->add_option("--jobs", ro->jobs, "runs at a time (default 2)");
  run->add_option("--set", f->sets,
                  "KEY=VALUE or train.KEY=VALUE for every run");
  run->add_option("--out", f->out, "grid directory")->required();
  run->add_option("--bin", ro->bin, "directory of the gamatr binaries");
  run->add_option("--distributed", f->workers,
                  "run each run over deploy/gamatr-launch with this many "
                  "rollout workers (each sim steps envs / W envs)");
  run->add_option("--launcher", ro->launcher,
                  "the launcher (default: deploy/gamatr-launch beside the "
                  "build)");
  run->add_option("--domain-base", ro->domain_base,
                  "distributed: the DDS domain of the first run; run k "
                  "uses base + k % 80 (default 150, at most 151)");
}

void AddReportFlags(CLI::App* rep, std::string* dir, int* last, EvalOptions* ev,
                    std::string* kinds, std::string* of, BrOptions* br,
                    RunOptions* ro) {
  rep->add_option("DIR", *dir, "grid directory")->required();
  rep->add_option("--last", *last,
                  "iterations averaged per run (default: those of the last "
                  "20 episodes, at least 5)");
  rep->add_flag("--evaluate", ev->enabled,
                "first evaluate every finished run's checkpoint and every "
                "built-in policy on the same --evaluate-episodes episodes, "
                "then add their normalised scores and probabilities of "
                "improvement");
  rep->add_option("--evaluate-episodes", ev->episodes,
                  "episodes of --evaluate (default 32)");
  rep->add_flag("--exploitability", br->enabled,
                "first train a best response to every finished run and agent, "
                "then add the NE-gap table");
  rep->add_option("--br-algo", br->algo,
                  "best-response learner: own (default: the run's algorithm, "
                  "resumed from its checkpoint with its critic) or an "
                  "algorithm started from the run's actor");
  rep->add_option("--br-kinds", *kinds,
                  "responses for --exploitability, comma-separated: own, "
                  "fresh, deviations (default own,deviations)");
  rep->add_option("--br-of", *of,
                  "responses and NE-gap rows only for the runs of these "
                  "algorithms, comma-separated (default: all of the grid's)");
  rep->add_option("--br-episodes", br->episodes,
                  "best-response budget in episodes (default 100)");
  rep->add_option("--eval-episodes", br->eval_episodes,
                  "best response: evaluation episodes (default 8)");
  rep->add_option("--jobs", ro->jobs,
                  "evaluations and best-response runs at a time (default 2)");
  rep->add_option("--bin", ro->bin, "directory of the gamatr binaries");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gamatr-experiment: the paper's experiment grid"};
  app.require_subcommand(1);
  GridFlags gf;
  RunOptions ro;
  BrOptions br;
  std::string dir, br_kinds = "own,deviations", br_of;
  int last = 0;
  EvalOptions ev;
  CLI::App* run = app.add_subcommand("run", "run (or resume) the grid");
  AddRunFlags(run, &gf, &ro);
  CLI::App* rep = app.add_subcommand("report", "tables and figures of a grid");
  AddReportFlags(rep, &dir, &last, &ev, &br_kinds, &br_of, &br, &ro);
  if (const int rc = gamatr::tool::ParseCommandLine(app, argc, argv); rc >= 0)
    return rc;
  try {
    if (ro.bin.empty()) ro.bin = SelfDir(argv[0]);
    if (ro.jobs < 1) throw Failure{2, "--jobs: must be >= 1"};
    if (*run)
      return RunGrid(GridOf(gf, run->count("--distributed") > 0, &ro), gf.out,
                     ro);
    CheckReportFlags(br_kinds, br_of, rep->count("--last") > 0, last,
                     rep->count("--evaluate-episodes") > 0, ev, &br);
    return Report(dir, last, ev, br, ro);
  } catch (const Failure& f) {
    std::fprintf(stderr, "gamatr-experiment: error: %s\n", f.msg.c_str());
    return f.code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gamatr-experiment: error: %s\n", e.what());
    return 1;
  }
}
