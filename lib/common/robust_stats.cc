#include "common/robust_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

namespace gamatr {

namespace {

Status CheckTasks(const TaskScores& s, const char* what) {
  if (s.empty())
    return Status::InvalidArgument(std::string(what) + ": no task");
  for (size_t t = 0; t < s.size(); ++t) {
    if (s[t].empty()) {
      return Status::InvalidArgument(std::string(what) + ": task " +
                                     std::to_string(t) + " has no run");
    }
  }
  return Status::Ok();
}

// Linear interpolation between order statistics (numpy's default).
double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q / 100.0 * static_cast<double>(v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] + f * (v[i + 1] - v[i]) : v[i];
}

// One stratified resample of `s`: each task's runs drawn with replacement.
void Resample(const TaskScores& s, std::mt19937_64* rng, TaskScores* out) {
  out->resize(s.size());
  for (size_t t = 0; t < s.size(); ++t) {
    const auto& runs = s[t];
    auto& dst = (*out)[t];
    dst.resize(runs.size());
    std::uniform_int_distribution<size_t> pick(0, runs.size() - 1);
    for (double& x : dst) x = runs[pick(*rng)];
  }
}

IntervalEstimate FromReplicates(double point, const std::vector<double>& r) {
  IntervalEstimate e;
  e.point = point;
  e.lo = Percentile(r, 2.5);
  e.hi = Percentile(r, 97.5);
  return e;
}

}  // namespace

double InterquartileMean(const std::vector<double>& scores) {
  if (scores.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> v = scores;
  std::sort(v.begin(), v.end());
  const size_t cut = v.size() / 4;
  double sum = 0;
  for (size_t i = cut; i < v.size() - cut; ++i) sum += v[i];
  return sum / static_cast<double>(v.size() - 2 * cut);
}

double InterquartileMean(const TaskScores& scores) {
  std::vector<double> pooled;
  for (const auto& t : scores) pooled.insert(pooled.end(), t.begin(), t.end());
  return InterquartileMean(pooled);
}

double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y) {
  const size_t tasks = std::min(x.size(), y.size());
  if (tasks == 0) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (size_t t = 0; t < tasks; ++t) {
    double wins = 0;
    for (double a : x[t]) {
      for (double b : y[t]) wins += a > b ? 1.0 : (a == b ? 0.5 : 0.0);
    }
    sum += wins / static_cast<double>(x[t].size() * y[t].size());
  }
  return sum / static_cast<double>(tasks);
}

Status BootstrapOptions::Validate() const {
  if (replicates < 100)
    return Status::InvalidArgument("replicates: must be >= 100");
  return Status::Ok();
}

Status StratifiedBootstrap(
    const TaskScores& scores,
    const std::function<double(const TaskScores&)>& statistic,
    const BootstrapOptions& o, IntervalEstimate* out) {
  GAMATR_RETURN_IF_ERROR(o.Validate());
  GAMATR_RETURN_IF_ERROR(CheckTasks(scores, "scores"));
  std::mt19937_64 rng(o.seed);
  std::vector<double> reps(o.replicates);
  TaskScores sample;
  for (double& r : reps) {
    Resample(scores, &rng, &sample);
    r = statistic(sample);
  }
  *out = FromReplicates(statistic(scores), reps);
  return Status::Ok();
}

Status ProbabilityOfImprovementCi(const TaskScores& x, const TaskScores& y,
                                  const BootstrapOptions& o,
                                  IntervalEstimate* out) {
  GAMATR_RETURN_IF_ERROR(o.Validate());
  GAMATR_RETURN_IF_ERROR(CheckTasks(x, "x"));
  GAMATR_RETURN_IF_ERROR(CheckTasks(y, "y"));
  if (x.size() != y.size())
    return Status::InvalidArgument("x, y: different numbers of tasks");
  std::mt19937_64 rng(o.seed);
  std::vector<double> reps(o.replicates);
  TaskScores xs, ys;
  for (double& r : reps) {
    Resample(x, &rng, &xs);
    Resample(y, &rng, &ys);
    r = ProbabilityOfImprovement(xs, ys);
  }
  *out = FromReplicates(ProbabilityOfImprovement(x, y), reps);
  return Status::Ok();
}

std::vector<double> ScoreDistribution(const TaskScores& scores,
                                      const std::vector<double>& thresholds) {
  std::vector<double> pooled;
  for (const auto& t : scores) pooled.insert(pooled.end(), t.begin(), t.end());
  std::vector<double> out;
  for (double tau : thresholds) {
    size_t above = 0;
    for (double s : pooled) above += s > tau;
    out.push_back(pooled.empty() ? 0.0
                                 : static_cast<double>(above) / pooled.size());
  }
  return out;
}

}  // namespace gamatr
