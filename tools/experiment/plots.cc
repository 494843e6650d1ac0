#include "plots.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "common/gnuplot.h"
#include "common/paths.h"
#include "common/stats.h"

namespace fs = std::filesystem;

namespace gamatr::experiment {
namespace {

std::string Colour(size_t i) { return std::to_string(i % 8 + 1); }

// The learning curve's column of every finished run (seed) of `algo`.
std::vector<std::vector<double>> FinishedCurves(const Grid& g,
                                                const std::string& out,
                                                const std::string& scenario,
                                                const std::string& algo,
                                                const std::string& column) {
  std::vector<std::vector<double>> runs;
  for (uint64_t seed : g.seeds) {
    const std::string dir = RunDir(out, scenario, algo, seed);
    if (!fs::exists(dir + "/done")) continue;
    std::vector<double> v = CsvColumn(CurvePath(g, dir), column);
    if (!v.empty()) runs.push_back(std::move(v));
  }
  return runs;
}

// Trailing mean over `w` values (fewer at the start).
std::vector<double> Smooth(const std::vector<double>& v, int w) {
  std::vector<double> out(v.size());
  double sum = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= static_cast<size_t>(w)) sum -= v[i - w];
    out[i] = sum / std::min<size_t>(i + 1, w);
  }
  return out;
}

// Runs gnuplot on `script` in the report folder; `data` (the script's data
// file) is removed on success.
Status RunGnuplot(const std::string& out, const std::string& script_text,
                  const std::string& data) {
  GAMATR_RETURN_IF_ERROR(Gnuplot(out + "/report", script_text));
  fs::remove(data);
  return Status::Ok();
}

std::string Header(const std::string& png, int width, int height, int rows) {
  return GnuplotPng(png, width, height) + "set multiplot layout " +
         std::to_string(rows) + ",1\nset grid\n";
}

struct TraceRow {
  int step = 0, id = 0, uav = 0;
  bool is_uav = false;
  double x = 0, y = 0;
};

std::vector<TraceRow> ReadTrace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> f;
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() != 7) continue;
    TraceRow r;
    r.step = std::atoi(f[0].c_str());
    r.is_uav = f[1] == "uav";
    r.id = std::atoi(f[2].c_str());
    r.x = std::atof(f[3].c_str());
    r.y = std::atof(f[4].c_str());
    r.uav = std::atoi(f[6].c_str());
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

Status PlotCurves(const Grid& g, const std::string& out,
                  const std::string& scenario, const ScenarioPlan& plan) {
  const int M = plan.params.M;
  const int window = IterationsOfEpisodes(plan, 20);
  const std::string dat = out + "/report/.curves-" + scenario + ".dat";
  std::ofstream d(dat);
  std::vector<std::string> plots(M);
  int block = 0;
  for (int m = 0; m < M; ++m) {
    for (size_t a = 0; a < g.algos.size(); ++a) {
      const std::string& algo = g.algos[a];
      std::vector<std::vector<double>> seeds = FinishedCurves(
          g, out, scenario, algo, "reward_uav" + std::to_string(m + 1));
      if (seeds.empty()) continue;
      size_t len = SIZE_MAX;
      for (auto& s : seeds) {
        s = Smooth(s, window);
        len = std::min(len, s.size());
      }
      for (size_t i = 0; i < len; ++i) {
        std::vector<double> x;
        for (const auto& s : seeds) x.push_back(s[i]);
        const MeanCi c = MeanWithCi95(x);
        d << (i + 1) * plan.episodes_per_iteration << " " << c.mean << " "
          << c.mean - c.half_width << " " << c.mean + c.half_width << "\n";
      }
      d << "\n\n";
      const std::string idx = "'" + dat + "' index " + std::to_string(block);
      plots[m] += std::string(plots[m].empty() ? "" : ", ") + idx +
                  " using 1:3:4 with filledcurves fs transparent solid 0.2 "
                  "lc " +
                  Colour(a) + " notitle, " + idx +
                  " using 1:2 with lines lw 2 lc " + Colour(a) + " title '" +
                  algo + " (n=" + std::to_string(seeds.size()) + ")'";
      ++block;
    }
  }
  d.close();
  if (plots[0].empty()) return Status::Ok();
  std::ostringstream gp;
  gp << Header(out + "/report/curves-" + scenario + ".png", 1100, 380 * M, M)
     << "set key top left box opaque\nset xlabel 'episode'\n"
     << "set ylabel 'episode reward'\n";
  for (int m = 0; m < M; ++m) {
    gp << "set title '" << scenario << ", UAV " << m + 1
       << ": mean over the finished seeds (n), 95 % CI; each run smoothed "
          "over 20 episodes'\nplot "
       << plots[m] << "\n";
  }
  gp << "unset multiplot\n";
  return RunGnuplot(out, gp.str(), dat);
}

Status PlotBoxes(const Grid& g, const std::string& out,
                 const std::string& scenario, const ScenarioPlan& plan) {
  const int M = plan.params.M;
  const std::string dat = out + "/report/.box-" + scenario + ".dat";
  std::ofstream d(dat);
  std::vector<std::string> plots(M);
  std::string xtics;
  int block = 0;
  for (int m = 0; m < M; ++m) {
    for (size_t a = 0; a < g.algos.size(); ++a) {
      size_t n = 0;
      for (const auto& run :
           FinishedCurves(g, out, scenario, g.algos[a],
                          "reward_uav" + std::to_string(m + 1))) {
        for (double v : run) {
          d << v << "\n";
          ++n;
        }
      }
      if (n == 0) continue;
      d << "\n\n";
      plots[m] += std::string(plots[m].empty() ? "" : ", ") + "'" + dat +
                  "' index " + std::to_string(block) + " using (" +
                  std::to_string(a + 1) + "):1 lc " + Colour(a) + " notitle";
      ++block;
    }
  }
  for (size_t a = 0; a < g.algos.size(); ++a)
    xtics += std::string(a ? ", " : "") + "'" + g.algos[a] + "' " +
             std::to_string(a + 1);
  d.close();
  if (plots[0].empty()) return Status::Ok();
  std::ostringstream gp;
  gp << Header(out + "/report/box-" + scenario + ".png", 1100, 380 * M, M)
     << "set style data boxplot\nset style boxplot outliers pointtype 7\n"
     << "set pointsize 0.3\nset style fill solid 0.3\nset boxwidth 0.6\n"
     << "set xtics (" << xtics << ")\nset xrange [0.4:" << g.algos.size() + 0.6
     << "]\nset ylabel 'mean episode reward'\n";
  for (int m = 0; m < M; ++m) {
    gp << "set title '" << scenario << ", UAV " << m + 1
       << ": every iteration of the finished seeds pooled'\nplot " << plots[m]
       << "\n";
  }
  gp << "unset multiplot\n";
  return RunGnuplot(out, gp.str(), dat);
}

Status PlotProfile(const std::string& out, const std::string& scenario,
                   const std::vector<std::string>& names,
                   const std::vector<double>& tau,
                   const std::vector<std::vector<double>>& share) {
  if (names.empty()) return Status::Ok();
  const std::string base = out + "/report/profile-" + scenario;
  std::ofstream csv(base + ".csv");
  csv << "tau";
  for (const auto& n : names) csv << "," << n;
  csv << "\n";
  for (size_t i = 0; i < tau.size(); ++i) {
    csv << tau[i];
    for (const auto& s : share) csv << "," << s[i];
    csv << "\n";
  }
  csv.close();
  std::ostringstream gp;
  gp << GnuplotPng(base + ".png", 900, 520) << "set grid\n"
     << "set datafile separator ','\nset key left bottom\nset title '"
     << scenario << ": performance profile (every run and UAV)'\n"
     << "set xlabel 'normalised reward tau (1: greedy-search)'\n"
     << "set ylabel 'share of scores > tau'\nset yrange [0:1.02]\nplot ";
  for (size_t a = 0; a < names.size(); ++a) {
    gp << (a ? ", " : "") << "'" << base << ".csv' using 1:" << a + 2
       << " with steps lw 2 lc " << Colour(a) << " dt " << a / 8 + 1
       << " title '" << names[a] << "'";
  }
  gp << "\n";
  // The CSV stays beside the figure.
  return Gnuplot(out + "/report", gp.str());
}

Status PlotTrajectory(const Grid& g, const std::string& out,
                      const std::string& scenario, const std::string& algo,
                      bool* drawn) {
  *drawn = false;
  std::vector<TraceRow> rows;
  uint64_t seed = 0;
  for (uint64_t s : g.seeds) {
    rows = ReadTrace(RunDir(out, scenario, algo, s) + "/trace.csv");
    if (!rows.empty()) {
      seed = s;
      break;
    }
  }
  if (rows.empty()) return Status::Ok();
  // Paths by entity, in step order (the file is written in step order).
  std::map<std::pair<bool, int>, std::vector<TraceRow>> paths;
  int first = rows.front().step, last = rows.front().step;
  for (const auto& r : rows) {
    paths[{r.is_uav, r.id}].push_back(r);
    first = std::min(first, r.step);
    last = std::max(last, r.step);
  }
  const std::string dat =
      out + "/report/.trajectory-" + scenario + "-" + algo + ".dat";
  std::ofstream d(dat);
  std::ostringstream plot, labels;
  int block = 0;
  auto add = [&](const std::vector<TraceRow>& p, const std::string& style) {
    for (const auto& r : p) d << r.x << " " << r.y << "\n";
    d << "\n\n";
    plot << (block ? ", " : "") << "'" << dat << "' index " << block << " "
         << style;
    ++block;
  };
  auto who = [](int uav) { return uav > 0 ? std::to_string(uav) : "-"; };
  for (const auto& [key, p] : paths) {
    const auto& [is_uav, id] = key;
    const TraceRow &a = p.front(), &b = p.back();
    if (is_uav) {
      add(p, "using 1:2 with linespoints lw 3 pt 7 ps 0.6 lc " +
                 Colour(id - 1) + " title 'UAV " + std::to_string(id) + "'");
      labels << "set label 'UAV " << id << "' at " << b.x << "," << b.y
             << " offset 1,1 font ',12' tc lt " << Colour(id - 1) << "\n";
      labels << "set object circle at " << a.x << "," << a.y
             << " size char 0.8 fs empty border lt " << Colour(id - 1) << "\n";
    } else {
      add(p, "using 1:2 with lines lw 1 dt 2 lc " +
                 Colour(std::max(b.uav, 1) - 1) + " notitle");
      labels << "set label 'GU " << id << "(" << who(a.uav) << "," << who(b.uav)
             << ")' at " << b.x << "," << b.y
             << " offset 0.6,-0.6 font ',10' point pt 5 ps 0.8 lt "
             << Colour(std::max(b.uav, 1) - 1) << "\n";
    }
  }
  d.close();
  std::ostringstream gp;
  gp << Header(out + "/report/trajectory-" + scenario + "-" + algo + ".png",
               900, 860, 1)
     << "set size ratio -1\nset key outside right top\nset xlabel 'x (m)'\n"
     << "set ylabel 'y (m)'\nset title \"" << scenario << ", " << algo
     << ", seed " << seed << ": steps " << first << "-" << last
     << " of one evaluation episode\\nGU n(a,b): served by UAV a at step "
     << first << " and by UAV b at step " << last << "; o: a UAV at step "
     << first << "\" font ',11'\n"
     << labels.str() << "plot " << plot.str() << "\nunset multiplot\n";
  GAMATR_RETURN_IF_ERROR(RunGnuplot(out, gp.str(), dat));
  *drawn = true;
  return Status::Ok();
}

}  // namespace gamatr::experiment
