#include "robust.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "common/robust_stats.h"
#include "finals.h"
#include "plots.h"

namespace fs = std::filesystem;

namespace gamatr::experiment {
namespace {

constexpr const char* kReference = "greedy-search";

// Per method, its normalised scores as tasks: [UAV][run] and the sum [run].
struct Normalised {
  std::string method;
  TaskScores uav;           // M tasks
  std::vector<double> sum;  // one task
  int runs = 0;
};

std::string Interval(const IntervalEstimate& e) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.3f [%.3f, %.3f]", e.point, e.lo, e.hi);
  return buf;
}

// One interval cell of a table: e in the Markdown row and its point, lo
// and hi in the CSV row, or "-" and three empty fields if !ok.
void IntervalCell(bool ok, const IntervalEstimate& e, std::ostringstream* md,
                  std::ostringstream* csv) {
  if (!ok) {
    *md << " - |";
    *csv << ",,,";
    return;
  }
  *md << " " << Interval(e) << " |";
  *csv << "," << e.point << "," << e.lo << "," << e.hi;
}

// The CSV header of an interval table: `lead`, then `stat`, lo and hi for
// each UAV and for each of `tails` (e.g. "iqm_uav1,lo_uav1,hi_uav1").
std::string IntervalCsvHeader(const std::string& lead, const std::string& stat,
                              int M, const std::vector<std::string>& tails) {
  std::ostringstream h;
  h << lead;
  auto group = [&](const std::string& of) {
    h << "," << stat << "_" << of << ",lo_" << of << ",hi_" << of;
  };
  for (int m = 1; m <= M; ++m) group("uav" + std::to_string(m));
  for (const std::string& t : tails) group(t);
  return h.str();
}

// The headers of IqmTable's and ImprovementTable's CSV rows.
std::string IqmCsvHeader(int M) {
  return IntervalCsvHeader("method,n", "iqm", M, {"sum", "all"});
}
std::string ImprovementCsvHeader(int M) {
  return IntervalCsvHeader("y,n", "p", M, {"all"});
}

Status Iqm(const TaskScores& s, IntervalEstimate* e) {
  return StratifiedBootstrap(
      s, [](const TaskScores& x) { return InterquartileMean(x); },
      BootstrapOptions{}, e);
}

// The IQM table of `all`: a Markdown table (after `caption`) and CSV rows
// that start with `lead` (each ending in a comma) and the method.
void IqmTable(const std::string& caption, const std::string& lead, int M,
              const std::vector<Normalised>& all, std::ostringstream* md,
              std::ostringstream* csv) {
  *md << caption << "\n\n| method | n |";
  for (int m = 1; m <= M; ++m) *md << " UAV " << m << " |";
  *md << " sum | all UAVs |\n|---|---|";
  for (int i = 0; i < M + 2; ++i) *md << "---|";
  *md << "\n";
  for (const Normalised& n : all) {
    *md << "| " << n.method << " | " << n.runs << " |";
    *csv << lead << n.method << "," << n.runs;
    auto cell = [&](const TaskScores& s) {
      IntervalEstimate e;
      IntervalCell(n.runs > 0 && Iqm(s, &e).ok(), e, md, csv);
    };
    for (int m = 0; m < M; ++m) cell({n.uav[m]});
    cell({n.sum});
    cell(n.uav);
    *md << "\n";
    *csv << "\n";
  }
}

// The probability-of-improvement table of x over every other method of
// `all` with runs, as IqmTable.
void ImprovementTable(const std::string& caption, const std::string& lead,
                      int M, const Normalised& x,
                      const std::vector<Normalised>& all,
                      std::ostringstream* md, std::ostringstream* csv) {
  *md << caption << " P(" << x.method << " > Y), the share of pairs of runs ("
      << x.method << ", Y) in which " << x.method << "'s normalised reward "
      << "is higher (ties count 1/2) [stratified-bootstrap 95 % interval]; "
      << "all UAVs: the mean over UAVs. Above 0.5: " << x.method
      << " tends to do better; an interval that holds 0.5 does not tell "
      << "them apart.\n\n| Y | n |";
  for (int m = 1; m <= M; ++m) *md << " UAV " << m << " |";
  *md << " all UAVs |\n|---|---|";
  for (int i = 0; i < M + 1; ++i) *md << "---|";
  *md << "\n";
  for (const Normalised& y : all) {
    if (y.method == x.method || y.runs == 0) continue;
    *md << "| " << y.method << " | " << y.runs << " |";
    *csv << lead << y.method << "," << y.runs;
    auto cell = [&](const TaskScores& a, const TaskScores& b) {
      IntervalEstimate e;
      IntervalCell(
          ProbabilityOfImprovementCi(a, b, BootstrapOptions{}, &e).ok(), e, md,
          csv);
    };
    for (int m = 0; m < M; ++m) cell({x.uav[m]}, {y.uav[m]});
    cell(x.uav, y.uav);
    *md << "\n";
    *csv << "\n";
  }
}

// The method the improvement tables compare: ga-matr if it has runs, else
// the grid's first algorithm; null if neither has.
const Normalised* Subject(const Grid& g, const std::vector<Normalised>& all) {
  for (const Normalised& n : all) {
    if (n.method == "ga-matr" && n.runs > 0) return &n;
  }
  for (const Normalised& n : all) {
    if (n.runs > 0 && n.method == g.algos.front()) return &n;
  }
  return nullptr;
}

void Write(const std::string& base, const std::ostringstream& md,
           const std::ostringstream& csv) {
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();
  std::cout << md.str() << "\n";
}

// Scores divided per UAV by `scale` (the sum by the sum of scale).
void AddScores(const std::vector<double>& reward,
               const std::vector<double>& scale, Normalised* n) {
  double s = 0, scale_sum = 0;
  for (size_t m = 0; m < scale.size(); ++m) {
    n->uav[m].push_back(reward[m] / scale[m]);
    s += reward[m];
    scale_sum += scale[m];
  }
  n->sum.push_back(s / scale_sum);
  ++n->runs;
}

// The lines "eval_<mode>: v1 v2 ..." of a gamatr-train --evaluate output,
// M values each, into (*r)[k] for modes[k]; false unless every mode has one.
bool ReadEvaluations(const std::string& path,
                     const std::vector<std::string>& modes, int M,
                     std::vector<std::vector<double>>* r) {
  std::ifstream in(path);
  r->assign(modes.size(), {});
  size_t found = 0;
  for (std::string line; std::getline(in, line);) {
    for (size_t k = 0; k < modes.size(); ++k) {
      const std::string key = "eval_" + modes[k] + ":";
      if (line.compare(0, key.size(), key) != 0 || !(*r)[k].empty()) continue;
      std::istringstream ss(line.substr(key.size()));
      for (double v; ss >> v;) (*r)[k].push_back(v);
      if (static_cast<int>((*r)[k].size()) != M) return false;
      ++found;
    }
  }
  return found == modes.size();
}

}  // namespace

Status RobustReport(const Grid& g, const std::string& out,
                    const std::string& scenario, int M, int last,
                    std::vector<std::string>* written) {
  const std::vector<Final> ref = FinalsOf(g, out, scenario, kReference, M, 0);
  if (ref.empty()) {
    std::printf("report: %s: no %s rollout, no normalised scores\n",
                scenario.c_str(), kReference);
    return Status::Ok();
  }
  std::vector<double> scale(M, 0.0);
  for (const Final& f : ref) {
    for (int m = 0; m < M; ++m) scale[m] += f.reward[m] / ref.size();
  }
  std::vector<std::string> methods = kPolicies;
  methods.insert(methods.end(), g.algos.begin(), g.algos.end());
  std::vector<Normalised> all;
  for (const auto& method : methods) {
    Normalised n;
    n.method = method;
    n.uav.resize(M);
    for (const Final& f : FinalsOf(g, out, scenario, method, M, last))
      AddScores(f.reward, scale, &n);
    all.push_back(std::move(n));
  }
  std::ostringstream md, csv;
  csv << IqmCsvHeader(M) << "\n";
  IqmTable(std::string("Normalised final reward, ") + scenario +
               ": each run's reward per UAV divided by " + kReference +
               "'s mean for that UAV (the sum by its summed reward); IQM "
               "over runs [stratified-bootstrap 95 % interval]; all UAVs: "
               "the IQM over every (run, UAV) score, tasks = UAVs.",
           "", M, all, &md, &csv);
  Write(out + "/report/robust-" + scenario, md, csv);
  written->push_back("robust-" + scenario + ".md");
  if (const Normalised* x = Subject(g, all)) {
    std::ostringstream imd, icsv;
    icsv << ImprovementCsvHeader(M) << "\n";
    ImprovementTable("Probability of improvement, " + scenario + ":", "", M, *x,
                     all, &imd, &icsv);
    Write(out + "/report/improvement-" + scenario, imd, icsv);
    written->push_back("improvement-" + scenario + ".md");
  }
  // The performance profile over tau in [0, 1.5].
  std::vector<double> tau;
  for (int i = 0; i <= 150; ++i) tau.push_back(i / 100.0);
  std::vector<std::string> names;
  std::vector<std::vector<double>> share;
  for (const Normalised& n : all) {
    if (n.runs == 0) continue;
    names.push_back(n.method);
    share.push_back(ScoreDistribution(n.uav, tau));
  }
  GAMATR_RETURN_IF_ERROR(PlotProfile(out, scenario, names, tau, share));
  written->push_back("profile-" + scenario + ".png");
  return Status::Ok();
}

Status EvaluationReport(const Grid& g, const std::string& out,
                        const std::string& scenario, int M, int episodes,
                        std::vector<std::string>* written) {
  auto policy_reward = [&](const std::string& p, std::vector<double>* r) {
    Final f;
    if (!FinalOfRollout(
            PolicyEvalDir(out, scenario, p, episodes) + "/rollout.txt", M, &f))
      return false;
    *r = f.reward;
    return true;
  };
  std::vector<double> scale;
  if (!policy_reward(kReference, &scale)) {
    std::printf("report: %s: no %s evaluation, no evaluation scores\n",
                scenario.c_str(), kReference);
    return Status::Ok();
  }
  const std::vector<std::string> modes = {"deterministic", "sampled"};
  // [mode][method], and the raw rewards [mode][method][UAV][run].
  std::vector<std::vector<Normalised>> all(modes.size());
  std::vector<std::vector<TaskScores>> raw(modes.size());
  // A method's rows in every mode, then its runs' rewards added to them.
  auto start = [&](const std::string& method) {
    for (size_t k = 0; k < modes.size(); ++k) {
      Normalised n;
      n.method = method;
      n.uav.resize(M);
      all[k].push_back(std::move(n));
      raw[k].emplace_back(M);
    }
  };
  auto add = [&](size_t k, const std::vector<double>& r) {
    AddScores(r, scale, &all[k].back());
    for (int m = 0; m < M; ++m) raw[k].back()[m].push_back(r[m]);
  };
  for (const auto& p : kPolicies) {
    start(p);
    std::vector<double> r;
    if (!policy_reward(p, &r)) continue;
    for (size_t k = 0; k < modes.size(); ++k) add(k, r);  // no modes of its own
  }
  for (const auto& algo : g.algos) {
    start(algo);
    for (uint64_t seed : g.seeds) {
      const std::string dir =
          RunEvalDir(RunDir(out, scenario, algo, seed), episodes);
      std::vector<std::vector<double>> r;
      if (!fs::exists(dir + "/done") ||
          !ReadEvaluations(dir + "/eval.txt", modes, M, &r))
        continue;
      for (size_t k = 0; k < modes.size(); ++k) add(k, r[k]);
    }
  }
  std::ostringstream md, csv, imd, icsv;
  md << "Evaluation, " << scenario << ": each run's final checkpoint on "
     << episodes << " evaluation episodes (seed " << rl::kEvalSeed
     << "), its actions sampled and deterministic (each head's mode); the "
     << "built-in policies on the same episodes (one rollout each, the same "
     << "in both modes). " << kReference << " there:";
  for (int m = 0; m < M; ++m) {
    char v[32];
    std::snprintf(v, sizeof v, "%.1f", scale[m]);
    md << (m ? "," : "") << " UAV " << m + 1 << " " << v;
  }
  md << ".\n\nReward per episode, mean ± 95 % CI over seeds:\n\n| method | n |";
  for (int m = 1; m <= M; ++m)
    for (const auto& mode : modes) md << " UAV " << m << " " << mode << " |";
  md << "\n|---|---|";
  for (size_t i = 0; i < M * modes.size(); ++i) md << "---|";
  md << "\n";
  for (size_t i = 0; i < all[0].size(); ++i) {
    md << "| " << all[0][i].method << " | " << all[0][i].runs << " |";
    for (int m = 0; m < M; ++m)
      for (size_t k = 0; k < modes.size(); ++k)
        md << " " << Cell(MeanWithCi95(raw[k][i][m]), 1) << " |";
    md << "\n";
  }
  md << "\n";
  csv << "mode," << IqmCsvHeader(M) << "\n";
  icsv << "mode," << ImprovementCsvHeader(M) << "\n";
  for (size_t k = 0; k < modes.size(); ++k) {
    IqmTable("Normalised, " + modes[k] +
                 ": each run's reward per UAV on "
                 "those episodes divided by " +
                 kReference +
                 "'s (the sum by "
                 "its summed reward); IQM over runs [stratified-bootstrap "
                 "95 % interval]; all UAVs: tasks = UAVs.",
             modes[k] + ",", M, all[k], &md, &csv);
    md << "\n";
    if (const Normalised* x = Subject(g, all[k])) {
      ImprovementTable("Probability of improvement, " + scenario +
                           ", the "
                           "evaluation episodes, " +
                           modes[k] + ":",
                       modes[k] + ",", M, *x, all[k], &imd, &icsv);
      imd << "\n";
    }
  }
  Write(out + "/report/evaluation-" + scenario, md, csv);
  written->push_back("evaluation-" + scenario + ".md");
  if (!imd.str().empty()) {
    Write(out + "/report/improvement-eval-" + scenario, imd, icsv);
    written->push_back("improvement-eval-" + scenario + ".md");
  }
  return Status::Ok();
}

}  // namespace gamatr::experiment
