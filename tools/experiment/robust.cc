#include "robust.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "common/robust_stats.h"
#include "finals.h"
#include "plots.h"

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

Status Iqm(const TaskScores& s, IntervalEstimate* e) {
  return StratifiedBootstrap(
      s, [](const TaskScores& x) { return InterquartileMean(x); },
      BootstrapOptions{}, e);
}

void ScoreTable(const std::string& out, const std::string& scenario, int M,
                const std::vector<Normalised>& all) {
  std::ostringstream md, csv;
  md << "Normalised final reward, " << scenario << ": each run's reward per "
     << "UAV divided by " << kReference << "'s mean for that UAV (the sum "
     << "by its summed reward); IQM over runs [stratified-bootstrap 95 % "
     << "interval]; all UAVs: the IQM over every (run, UAV) score, tasks = "
     << "UAVs.\n\n| method | n |";
  csv << "method,n";
  for (int m = 1; m <= M; ++m) {
    md << " UAV " << m << " |";
    csv << ",iqm_uav" << m << ",lo_uav" << m << ",hi_uav" << m;
  }
  md << " sum | all UAVs |\n|---|---|";
  csv << ",iqm_sum,lo_sum,hi_sum,iqm_all,lo_all,hi_all\n";
  for (int i = 0; i < M + 2; ++i) md << "---|";
  md << "\n";
  for (const Normalised& n : all) {
    md << "| " << n.method << " | " << n.runs << " |";
    csv << n.method << "," << n.runs;
    auto cell = [&](const TaskScores& s) {
      IntervalEstimate e;
      if (n.runs == 0 || !Iqm(s, &e).ok()) {
        md << " - |";
        csv << ",,,";
        return;
      }
      md << " " << Interval(e) << " |";
      csv << "," << e.point << "," << e.lo << "," << e.hi;
    };
    for (int m = 0; m < M; ++m) cell({n.uav[m]});
    cell({n.sum});
    cell(n.uav);
    md << "\n";
    csv << "\n";
  }
  const std::string base = out + "/report/robust-" + scenario;
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();
  std::cout << md.str() << "\n";
}

void ImprovementTable(const std::string& out, const std::string& scenario,
                      int M, const Normalised& x,
                      const std::vector<Normalised>& all) {
  std::ostringstream md, csv;
  md << "Probability of improvement, " << scenario << ": P(" << x.method
     << " > Y), the share of pairs of runs (" << x.method << ", Y) in "
     << "which " << x.method << "'s normalised reward is higher (ties "
     << "count 1/2) [stratified-bootstrap 95 % interval]; all UAVs: the "
     << "mean over UAVs. Above 0.5: " << x.method << " tends to do better; "
     << "an interval that holds 0.5 does not tell them apart.\n\n| Y | n |";
  csv << "y,n";
  for (int m = 1; m <= M; ++m) {
    md << " UAV " << m << " |";
    csv << ",p_uav" << m << ",lo_uav" << m << ",hi_uav" << m;
  }
  md << " all UAVs |\n|---|---|";
  csv << ",p_all,lo_all,hi_all\n";
  for (int i = 0; i < M + 1; ++i) md << "---|";
  md << "\n";
  for (const Normalised& y : all) {
    if (y.method == x.method || y.runs == 0) continue;
    md << "| " << y.method << " | " << y.runs << " |";
    csv << y.method << "," << y.runs;
    auto cell = [&](const TaskScores& a, const TaskScores& b) {
      IntervalEstimate e;
      if (!ProbabilityOfImprovementCi(a, b, BootstrapOptions{}, &e).ok()) {
        md << " - |";
        csv << ",,,";
        return;
      }
      md << " " << Interval(e) << " |";
      csv << "," << e.point << "," << e.lo << "," << e.hi;
    };
    for (int m = 0; m < M; ++m) cell({x.uav[m]}, {y.uav[m]});
    cell(x.uav, y.uav);
    md << "\n";
    csv << "\n";
  }
  const std::string base = out + "/report/improvement-" + scenario;
  std::ofstream(base + ".md") << md.str();
  std::ofstream(base + ".csv") << csv.str();
  std::cout << md.str() << "\n";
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
  double scale_sum = 0;
  for (const Final& f : ref) {
    for (int m = 0; m < M; ++m) scale[m] += f.reward[m] / ref.size();
  }
  for (double s : scale) scale_sum += s;
  std::vector<std::string> methods = kPolicies;
  methods.insert(methods.end(), g.algos.begin(), g.algos.end());
  std::vector<Normalised> all;
  for (const auto& method : methods) {
    Normalised n;
    n.method = method;
    n.uav.resize(M);
    for (const Final& f : FinalsOf(g, out, scenario, method, M, last)) {
      double s = 0;
      for (int m = 0; m < M; ++m) {
        n.uav[m].push_back(f.reward[m] / scale[m]);
        s += f.reward[m];
      }
      n.sum.push_back(s / scale_sum);
      ++n.runs;
    }
    all.push_back(std::move(n));
  }
  ScoreTable(out, scenario, M, all);
  written->push_back("robust-" + scenario + ".md");
  const Normalised* x = nullptr;
  for (const Normalised& n : all) {
    if (n.method == "ga-matr" && n.runs > 0) x = &n;
  }
  for (const Normalised& n : all) {
    if (!x && n.runs > 0 && n.method == g.algos.front()) x = &n;
  }
  if (x) {
    ImprovementTable(out, scenario, M, *x, all);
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

}  // namespace gamatr::experiment
