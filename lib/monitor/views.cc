#include "monitor/views.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/gnuplot.h"
#include "common/paths.h"
#include "common/stats.h"

namespace gamatr::monitor {

using nlohmann::json;

std::string CurvesJson(const Recorder& r) {
  std::vector<Recorder::CurvePoint> pts;
  r.Curves(&pts);
  std::map<std::tuple<std::string, std::string, int>, json> by;
  for (const auto& p : pts)
    by[{p.run, p.algo, p.uav}].push_back({p.step, p.value});
  json out = json::array();
  for (auto& [k, v] : by) {
    out.push_back({{"run", std::get<0>(k)},
                   {"algo", std::get<1>(k)},
                   {"uav", std::get<2>(k)},
                   {"points", v}});
  }
  return out.dump();
}

std::string GroupsJson(const Recorder& r) {
  std::vector<Recorder::CurvePoint> pts;
  r.Curves(&pts);
  struct Group {
    std::vector<std::string> runs;
    std::map<std::string, json> curves;                   // run -> points
    std::map<int64_t, std::vector<double>> by_iteration;  // over runs
    std::map<int64_t, std::vector<double>> episodes;      // over runs
  };
  // (scenario, algo, uav) -> group
  std::map<std::tuple<std::string, std::string, int>, Group> groups;
  for (const auto& p : pts) {
    Group& g = groups[{p.scenario, p.algo, p.uav}];
    if (!g.curves.count(p.run)) g.runs.push_back(p.run);
    const json played = p.episodes >= 0 ? json(p.episodes) : json(nullptr);
    g.curves[p.run].push_back({p.step, p.value, played});
    g.by_iteration[p.step].push_back(p.value);
    if (p.episodes >= 0) g.episodes[p.step].push_back(p.episodes);
  }
  json out = json::array();
  for (auto& [k, g] : groups) {
    json points = json::array(), curves = json::array();
    for (const auto& [it, values] : g.by_iteration) {
      const MeanCi ci = MeanWithCi95(values);
      // The episodes played by then, the mean over the runs that recorded
      // them (a grid's runs agree).
      json played = nullptr;
      const auto e = g.episodes.find(it);
      if (e != g.episodes.end()) {
        double sum = 0;
        for (double x : e->second) sum += x;
        played = sum / static_cast<double>(e->second.size());
      }
      points.push_back({it, ci.mean, ci.mean - ci.half_width,
                        ci.mean + ci.half_width, ci.n, played});
    }
    for (const std::string& run : g.runs) curves.push_back(g.curves[run]);
    out.push_back({{"scenario", std::get<0>(k)},
                   {"algo", std::get<1>(k)},
                   {"uav", std::get<2>(k)},
                   {"runs", g.runs},
                   {"points", points},
                   {"curves", curves}});
  }
  return out.dump();
}

std::string BoxJson(const Recorder& r) {
  std::vector<Recorder::EpisodeRow> rows;
  r.Episodes(&rows);
  std::map<std::tuple<std::string, std::string, int, std::string>, json> by;
  for (const auto& e : rows)
    by[{e.run, e.algo, e.uav, e.scenario}].push_back(e.reward);
  json out = json::array();
  for (auto& [k, v] : by) {
    out.push_back({{"run", std::get<0>(k)},
                   {"algo", std::get<1>(k)},
                   {"uav", std::get<2>(k)},
                   {"scenario", std::get<3>(k)},
                   {"rewards", v}});
  }
  return out.dump();
}

namespace {

struct WorkerTrace {
  std::string run;
  uint32_t worker = 0;
  int64_t iteration = -1;
  std::vector<const msg::EpisodeTrace*> agents;
};

// The latest iteration of every (run, worker) for which traces exist.
std::vector<WorkerTrace> GroupTraces(
    const std::vector<msg::EpisodeTrace>& all) {
  std::map<std::pair<std::string, uint32_t>, WorkerTrace> by;
  for (const auto& t : all) {
    auto& w = by[{t.run(), t.worker()}];
    w.run = t.run();
    w.worker = t.worker();
    if (t.iteration() > w.iteration) {
      w.iteration = t.iteration();
      w.agents.clear();
    }
    if (t.iteration() == w.iteration) w.agents.push_back(&t);
  }
  std::vector<WorkerTrace> out;
  for (auto& [k, v] : by) out.push_back(v);
  return out;
}

}  // namespace

std::string TraceJson(const Recorder& r) {
  std::vector<msg::EpisodeTrace> all;
  r.Traces(&all);
  json out = json::array();
  for (const auto& w : GroupTraces(all)) {
    json uavs = json::array(), gus = json::array();
    const int N =
        w.agents.empty() ? 0 : static_cast<int>(w.agents[0]->num_gus());
    std::vector<int> start(N, -1), end(N, -1);
    // Per-step owners, when every agent's trace has its T x N pairing.
    const int T = w.agents.empty() ? 0 : w.agents[0]->uav_xyz_size() / 3;
    bool per_step = N > 0 && T > 0;
    for (const auto* t : w.agents)
      per_step = per_step && t->pairing().size() == static_cast<size_t>(T) * N;
    std::vector<std::vector<int>> owner(per_step ? T : 0,
                                        std::vector<int>(N, -1));
    for (const auto* t : w.agents) {
      for (int s = 0; per_step && s < T; ++s)
        for (int g = 0; g < N; ++g)
          if (t->pairing()[static_cast<size_t>(s) * N + g])
            owner[s][g] = static_cast<int>(t->agent());
      json path = json::array();
      for (int i = 0; i + 2 < t->uav_xyz_size(); i += 3)
        path.push_back({t->uav_xyz(i), t->uav_xyz(i + 1)});
      uavs.push_back({{"agent", t->agent()}, {"path", path}});
      for (uint32_t g : t->pairing_start())
        if (g < static_cast<uint32_t>(N))
          start[g] = static_cast<int>(t->agent());
      for (uint32_t g : t->pairing_end())
        if (g < static_cast<uint32_t>(N)) end[g] = static_cast<int>(t->agent());
    }
    if (!w.agents.empty()) {
      const auto* t = w.agents[0];
      const int gu_steps = N > 0 ? t->gu_xy_size() / (2 * N) : 0;
      for (int g = 0; g < N; ++g) {
        json path = json::array();
        for (int s = 0; s < gu_steps; ++s)
          path.push_back(
              {t->gu_xy((s * N + g) * 2), t->gu_xy((s * N + g) * 2 + 1)});
        gus.push_back(path);
      }
    }
    out.push_back({{"run", w.run},
                   {"worker", w.worker},
                   {"iteration", w.iteration},
                   {"steps", T},
                   {"uavs", uavs},
                   {"gus", gus},
                   {"start_owner", start},
                   {"end_owner", end},
                   {"owner", owner}});
  }
  return out.dump();
}

namespace {

// A learner curve per (run, algo): values per UAV in step order.
using Series = std::map<std::pair<std::string, std::string>,
                        std::map<int, std::vector<double>>>;

// table.md and table.csv: per run and algorithm, the final reward per UAV
// (mean of the last 5 iterations).
Status WriteFinalTable(const Series& series, int M, const std::string& out) {
  std::ofstream md(out + "/table.md"), csv(out + "/table.csv");
  md << "| run | algorithm |";
  csv << "run,algorithm";
  for (int u = 1; u <= M; ++u) {
    md << " UAV BS " << u << " |";
    csv << ",uav" << u;
  }
  md << "\n|---|---|";
  for (int u = 1; u <= M; ++u) md << "---|";
  md << "\n";
  for (const auto& [k, m] : series) {
    md << "| " << k.first << " | " << k.second << " |";
    csv << k.first << "," << k.second;
    for (int u = 1; u <= M; ++u) {
      auto it = m.find(u);
      const std::vector<double> none;
      const auto& v = it == m.end() ? none : it->second;
      size_t n = std::min<size_t>(5, v.size());
      double s = 0;
      for (size_t i = v.size() - n; i < v.size(); ++i) s += v[i];
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.3f", n ? s / n : 0.0);
      md << " " << buf << " |";
      csv << "," << buf;
    }
    md << "\n";
    csv << "\n";
  }
  md.close();
  csv.close();
  if (!md || !csv) return Status::IoError(out + "/table.md: cannot write");
  return Status::Ok();
}

// curves.png: every (run, algo, UAV) curve.
Status PlotCurves(const std::vector<Recorder::CurvePoint>& pts,
                  const Series& series, const std::string& out) {
  std::ofstream dat(out + "/.curves.dat");
  int block = 0;
  std::string plot_cmd;
  for (const auto& [k, m] : series) {
    for (const auto& [u, v] : m) {
      for (const auto& p : pts) {
        if (p.run == k.first && p.uav == u)
          dat << p.step << " " << p.value << "\n";
      }
      dat << "\n\n";
      plot_cmd += std::string(plot_cmd.empty() ? "" : ", ") + "'" + out +
                  "/.curves.dat' index " + std::to_string(block++) +
                  " with lines lw 2 title '" + k.second + " (" + k.first +
                  ") UAV BS " + std::to_string(u) + "'";
    }
  }
  dat.close();
  return Gnuplot(
      out,
      GnuplotPng(out + "/curves.png", 1000, 600) +
          "set title 'Mean episode reward per UAV BS'\nset xlabel 'iteration'\n"
          "set ylabel 'mean episode reward (sum over the episode of r_m, "
          "Mbit/s)'\nset key top left box opaque\n"
          "set grid\nplot " +
          plot_cmd + "\n");
}

// boxplot.png: the sims' episode rewards per UAV (none: no figure).
Status PlotBoxes(const std::vector<Recorder::EpisodeRow>& eps,
                 const std::string& out) {
  std::ofstream bd(out + "/.box.dat");
  int nb = 0, max_uav = 1;
  for (const auto& e : eps) {
    bd << e.uav << " " << e.reward << "\n";
    ++nb;
    max_uav = std::max(max_uav, e.uav);
  }
  bd.close();
  if (nb == 0) return Status::Ok();
  return Gnuplot(
      out, GnuplotPng(out + "/boxplot.png", 800, 600) +
               "set title 'Episode reward per UAV BS (all recorded "
               "episodes)'\nset xlabel 'UAV BS'\n"
               "set ylabel 'episode reward'\nset style fill solid 0.3\nset "
               "boxwidth 0.5\nset grid y\n"
               "set xtics 1\nset xrange [0.5:" +
               std::to_string(max_uav) +
               ".5]\nunset key\n"
               "plot '" +
               out + "/.box.dat' using (1):2:(0.5):1 with boxplot\n");
}

// trajectory.png: the UAV paths and GU paths of one worker's traced
// episode, each GU labelled with its UAV at the first and the last step.
Status PlotTrajectory(const WorkerTrace& w, const std::string& out) {
  std::ofstream td(out + "/.trace.dat");
  std::string cmd;
  int idx = 0;
  const int N = static_cast<int>(w.agents[0]->num_gus());
  std::vector<int> start(N, -1), end(N, -1);
  for (const auto* t : w.agents) {
    for (int i = 0; i + 2 < t->uav_xyz_size(); i += 3)
      td << t->uav_xyz(i) << " " << t->uav_xyz(i + 1) << "\n";
    td << "\n\n";
    cmd += std::string(cmd.empty() ? "" : ", ") + "'" + out +
           "/.trace.dat' index " + std::to_string(idx++) +
           " with lines lw 3 title 'UAV BS " + std::to_string(t->agent() + 1) +
           "'";
    for (uint32_t g : t->pairing_start())
      if (g < static_cast<uint32_t>(N)) start[g] = static_cast<int>(t->agent());
    for (uint32_t g : t->pairing_end())
      if (g < static_cast<uint32_t>(N)) end[g] = static_cast<int>(t->agent());
  }
  const auto* t0 = w.agents[0];
  const int T = N > 0 ? t0->gu_xy_size() / (2 * N) : 0;
  std::string labels;
  for (int g = 0; g < N; ++g) {
    for (int s = 0; s < T; ++s)
      td << t0->gu_xy((s * N + g) * 2) << " " << t0->gu_xy((s * N + g) * 2 + 1)
         << "\n";
    td << "\n\n";
    cmd += ", '" + out + "/.trace.dat' index " + std::to_string(idx++) +
           " with lines dt 2 lc rgb '#999999' " +
           (g == 0 ? "title 'GU paths'" : "notitle");
    if (T > 0) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "set label 'GU %d(%d,%d)' at %f,%f font ',9'\n", g + 1,
                    start[g] + 1, end[g] + 1, t0->gu_xy(((T - 1) * N + g) * 2),
                    t0->gu_xy(((T - 1) * N + g) * 2 + 1));
      labels += buf;
    }
  }
  td.close();
  GAMATR_RETURN_IF_ERROR(Gnuplot(
      out,
      GnuplotPng(out + "/trajectory.png", 800, 800) +
          "set title 'Trajectories and pairing, worker " +
          std::to_string(w.worker) + ", iteration " +
          std::to_string(w.iteration) +
          " (GU n(start UAV, end UAV))'\nset xlabel 'x (m)'\nset ylabel 'y "
          "(m)'\n"
          "set xrange [-100:100]\nset yrange [-100:100]\nset size "
          "square\nset grid\n" +
          labels + "plot " + cmd + "\n"));
  std::filesystem::remove(out + "/.trace.dat");
  return Status::Ok();
}

}  // namespace

Status WriteReport(const Recorder& r, const std::string& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Status::IoError(out + ": " + ec.message());
  std::vector<Recorder::CurvePoint> pts;
  GAMATR_RETURN_IF_ERROR(r.Curves(&pts));
  if (pts.empty())
    return Status::NotFound(
        "report: no learner curves recorded in the database");
  Series series;
  for (const auto& p : pts) series[{p.run, p.algo}][p.uav].push_back(p.value);
  int M = 0;
  for (const auto& [k, m] : series) M = std::max(M, m.rbegin()->first);
  GAMATR_RETURN_IF_ERROR(WriteFinalTable(series, M, out));
  GAMATR_RETURN_IF_ERROR(PlotCurves(pts, series, out));
  std::vector<Recorder::EpisodeRow> eps;
  GAMATR_RETURN_IF_ERROR(r.Episodes(&eps));
  GAMATR_RETURN_IF_ERROR(PlotBoxes(eps, out));
  // The latest traced episode of worker 0.
  std::vector<msg::EpisodeTrace> all;
  GAMATR_RETURN_IF_ERROR(r.Traces(&all));
  const auto groups = GroupTraces(all);
  if (!groups.empty() && !groups[0].agents.empty())
    GAMATR_RETURN_IF_ERROR(PlotTrajectory(groups[0], out));
  std::filesystem::remove(out + "/.curves.dat");
  std::filesystem::remove(out + "/.box.dat");
  return Status::Ok();
}

}  // namespace gamatr::monitor
