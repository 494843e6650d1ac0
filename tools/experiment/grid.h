// The experiment grid of gamatr-experiment: what a grid directory holds and
// where each run's files are.
//
// Layout of DIR: grid.txt (Grid::Text; a rerun must name the same grid or
// one that Extends it),
// runs/<scenario>/<method>/s<seed>/ with train.csv, train.log, ckpt.pt,
// trace.csv and done for a learner (launch/ holding the launcher's run
// directory when the grid is distributed), rollout.txt for a built-in
// policy, br-uav<m>/ for a best response to the run and eval-e<E>/ for its
// checkpoint on E evaluation episodes (RunEvalDir); report/.
// Thread safety: plain value types and pure functions.
#ifndef GAMATR_TOOLS_EXPERIMENT_GRID_H_
#define GAMATR_TOOLS_EXPERIMENT_GRID_H_

#include <cstdint>
#include <string>
#include <vector>

#include "env/params.h"
#include "rl/rollout.h"

namespace gamatr::experiment {

extern const std::vector<std::string> kAlgos;     // the six learners
extern const std::vector<std::string> kPolicies;  // the built-in policies

// The algorithms in the order a grid starts their runs: the costliest
// first (the graph critics' runs take 2-3x the others' process time,
// docs/benchmarks.md), so that the last runs to start are short and the
// cores are not left to one long run at the end. Stable for equal costs.
std::vector<std::string> CostliestFirst(const std::vector<std::string>& algos);

struct Grid {
  std::vector<std::string> scenarios, algos;
  std::vector<uint64_t> seeds;
  int episodes = 1000;
  // Envs per iteration, in all; the trainer's default (rl/rollout.h). A
  // grid that does not set train.rollout_steps records the trainer's
  // default in its sets, so that its file says the window it ran.
  int envs = rl::kDefaultEnvs;
  int workers = 0;  // 0: in-process trainers; W: W rollout workers each
  std::vector<std::string> sets;  // --set flags passed to every run

  std::string Text() const;
  // True if this grid holds every run of `old` and differs from it only in
  // more scenarios, algorithms or seeds (the same episodes, envs, workers
  // and sets): a rerun may grow a grid this way.
  bool Extends(const Grid& old) const;
  // Throws tool::Failure (exit 2) naming `where` on a malformed file.
  static Grid Parse(const std::string& text, const std::string& where);
};

// The environment parameters and the iteration count of one scenario.
struct ScenarioPlan {
  env::EnvParams params;
  int rollout_steps = 0;  // as set (or the default); 0: T_max
  int window = 0;         // the effective steps per iteration
  int64_t iterations = 0;
  double episodes_per_iteration = 0;
};
// Throws tool::Failure (exit 2) on a bad scenario or rollout length.
ScenarioPlan Plan(const Grid& g, const std::string& scenario);
// The iterations that hold `episodes` episodes of a run (at least 5): the
// report's final-reward window and the curves' smoothing window.
int IterationsOfEpisodes(const ScenarioPlan& plan, int episodes);

std::string RunDir(const std::string& out, const std::string& scenario,
                   const std::string& method, uint64_t seed);
// The learning curve of a learner's run (train.csv, or the launcher's
// learner.csv for a distributed grid).
std::string CurvePath(const Grid& g, const std::string& run_dir);
// The final checkpoint of a learner's run (ckpt.pt, or the launcher's).
std::string CheckpointPath(const Grid& g, const std::string& run_dir);
// The evaluation on `episodes` episodes of rl::kEvalSeed (report
// --evaluate): a learner run's checkpoint in <run_dir>/eval-e<E>/ (eval.txt,
// gamatr-train --evaluate), a built-in policy's rollout of the same
// episodes, one per scenario, in runs/<scenario>/<policy>/eval-e<E>/
// (rollout.txt); each holds `done` when finished.
std::string RunEvalDir(const std::string& run_dir, int episodes);
std::string PolicyEvalDir(const std::string& out, const std::string& scenario,
                          const std::string& policy, int episodes);

std::vector<std::string> SplitComma(const std::string& s);
std::string Join(const std::vector<std::string>& v);
// "1-5" or "1,3,7"; throws tool::Failure naming --seeds.
std::vector<uint64_t> ParseSeeds(const std::string& s);

// Data rows of a CSV file (0 if absent).
int64_t CsvRows(const std::string& path);
// Column `name` of every row of a CSV file (empty if absent).
std::vector<double> CsvColumn(const std::string& path, const std::string& name);

}  // namespace gamatr::experiment

#endif  // GAMATR_TOOLS_EXPERIMENT_GRID_H_
