#include "monitor/import.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "bus/metrics.h"

namespace gamatr::monitor {

namespace fs = std::filesystem;
namespace mt = bus::metrics;
namespace lb = bus::metrics::label;

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size();
}

Status ImportRun(const fs::path& csv, const std::string& scenario,
                 const std::string& algo, const std::string& seed, Recorder* r,
                 ImportStats* stats, int64_t* last_iteration) {
  std::ifstream in(csv);
  if (!in) return Status::IoError(csv.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line))
    return Status::InvalidArgument(csv.string() + ": empty, no header");
  const std::vector<std::string> header = SplitCsv(line);
  int it_col = -1, episodes_col = -1;
  std::vector<std::pair<int, int>> uav_cols;  // (column, uav)
  for (size_t c = 0; c < header.size(); ++c) {
    if (header[c] == "iteration") it_col = static_cast<int>(c);
    if (header[c] == mt::kIterationEpisodes) episodes_col = static_cast<int>(c);
    if (header[c].rfind("reward_uav", 0) == 0) {
      const int uav = std::atoi(header[c].c_str() + 10);
      if (uav < 1)
        return Status::InvalidArgument(csv.string() + ": header column '" +
                                       header[c] + "' has no UAV number");
      uav_cols.emplace_back(static_cast<int>(c), uav);
    }
  }
  if (it_col < 0)
    return Status::InvalidArgument(csv.string() +
                                   ": header has no 'iteration' column");
  if (uav_cols.empty())
    return Status::InvalidArgument(csv.string() +
                                   ": header has no 'reward_uav<m>' column");
  const std::string run = scenario + "/" + algo + "/s" + seed;
  std::vector<msg::Metric> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size()) {
      return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                     ": " + std::to_string(cells.size()) +
                                     " cells, the header has " +
                                     std::to_string(header.size()));
    }
    double it = 0;
    if (!ParseDouble(cells[it_col], &it) || it < 0 ||
        it != static_cast<double>(static_cast<int64_t>(it))) {
      return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                     ": iteration '" + cells[it_col] +
                                     "' is not a whole number >= 0");
    }
    *last_iteration = static_cast<int64_t>(it);
    auto metric = [&](const char* name, double value) {
      msg::Metric m;
      m.set_source(mt::kLearner);
      m.set_name(name);
      m.set_step(static_cast<int64_t>(it));
      m.set_value(value);
      auto& l = *m.mutable_labels();
      l[lb::kRun] = run;
      l[lb::kAlgo] = algo;
      l[lb::kScenario] = scenario;
      l[lb::kSeed] = seed;
      return m;
    };
    if (episodes_col >= 0) {
      double e = 0;
      if (!ParseDouble(cells[episodes_col], &e) || !(e >= 0)) {
        return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                       ": " + mt::kIterationEpisodes + " '" +
                                       cells[episodes_col] +
                                       "' is not a number >= 0");
      }
      rows.push_back(metric(mt::kIterationEpisodes, e));
    }
    for (const auto& [c, uav] : uav_cols) {
      double v = 0;
      if (!ParseDouble(cells[c], &v)) {
        return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                       ": " + header[c] + " '" + cells[c] +
                                       "' is not a number");
      }
      msg::Metric m = metric(mt::kMeanEpisodeReward, v);
      (*m.mutable_labels())[lb::kUav] = std::to_string(uav);
      rows.push_back(std::move(m));
    }
  }
  std::vector<const msg::Metric*> ptrs;
  for (const msg::Metric& m : rows) ptrs.push_back(&m);
  GAMATR_RETURN_IF_ERROR(r->RecordMetrics(ptrs));
  ++stats->runs;
  stats->metrics += static_cast<int64_t>(rows.size());
  return Status::Ok();
}

// One row of trace.csv (gamatr-train --trace: step, kind, id, x, y, z, uav).
struct TraceRow {
  int64_t step;
  bool uav;
  int id, owner;
  double x, y, z;
};

// trace.csv's rows, with the number of UAVs (M), GUs (N) and the steps in
// order of first appearance.
struct TraceRows {
  std::vector<TraceRow> rows;
  std::vector<int64_t> steps;
  int M = 0, N = 0;
};

Status ReadTraceRows(const fs::path& csv, TraceRows* out) {
  std::ifstream in(csv);
  if (!in) return Status::IoError(csv.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || line != "step,kind,id,x,y,z,uav")
    return Status::InvalidArgument(csv.string() +
                                   ": header is not step,kind,id,x,y,z,uav");
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const std::vector<std::string> c = SplitCsv(line);
    double v[6];
    const int num[6] = {0, 2, 3, 4, 5, 6};
    bool ok = c.size() == 7 && (c[1] == "uav" || c[1] == "gu");
    for (int k = 0; ok && k < 6; ++k) ok = ParseDouble(c[num[k]], &v[k]);
    if (!ok || v[1] < 1 || v[5] < 1 || v[1] > 65536 || v[5] > 65536)
      return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                     ": not a trace row: '" + line + "'");
    TraceRow row{static_cast<int64_t>(v[0]),
                 c[1] == "uav",
                 static_cast<int>(v[1]),
                 static_cast<int>(v[5]),
                 v[2],
                 v[3],
                 v[4]};
    int& count = row.uav ? out->M : out->N;
    count = std::max(count, row.id);
    if (out->steps.empty() || out->steps.back() != row.step)
      out->steps.push_back(row.step);
    out->rows.push_back(row);
  }
  const size_t T = out->steps.size();
  if (T == 0 || out->M == 0 || out->N == 0 ||
      out->rows.size() != T * (out->M + out->N))
    return Status::InvalidArgument(csv.string() +
                                   ": not every step has every UAV and GU");
  return Status::Ok();
}

// The rows as one EpisodeTrace per UAV: its path, the GUs' paths and the
// GUs it served at each step. The rows must come step by step, each step
// with UAVs 1..M, then GUs 1..N.
Status BuildTraces(const fs::path& csv, const TraceRows& in,
                   std::vector<msg::EpisodeTrace>* traces) {
  const int M = in.M, N = in.N;
  const size_t T = in.steps.size();
  for (size_t i = 0; i < in.rows.size(); ++i) {
    const TraceRow& row = in.rows[i];
    const size_t s = i / (M + N);
    const int pos = static_cast<int>(i % (M + N));
    if (row.uav != (pos < M) || row.id != (pos < M ? pos : pos - M) + 1)
      return Status::InvalidArgument(
          csv.string() + ": step " + std::to_string(row.step) +
          ": rows not in order (UAVs 1..M, then GUs 1..N)");
    if (row.step != in.steps[s])
      return Status::InvalidArgument(csv.string() + ": step " +
                                     std::to_string(row.step) +
                                     " out of order");
    if (row.uav) {
      msg::EpisodeTrace& t = (*traces)[row.id - 1];
      for (double v : {row.x, row.y, row.z})
        t.add_uav_xyz(static_cast<float>(v));
      continue;
    }
    for (msg::EpisodeTrace& t : *traces) {
      t.add_gu_xy(static_cast<float>(row.x));
      t.add_gu_xy(static_cast<float>(row.y));
    }
    if (row.owner > M)
      return Status::InvalidArgument(
          csv.string() + ": GU " + std::to_string(row.id) + " served by UAV " +
          std::to_string(row.owner) + " of " + std::to_string(M));
    msg::EpisodeTrace& o = (*traces)[row.owner - 1];
    (*o.mutable_pairing())[s * N + row.id - 1] = 1;
    if (s == 0) o.add_pairing_start(static_cast<uint32_t>(row.id - 1));
    if (s + 1 == T) o.add_pairing_end(static_cast<uint32_t>(row.id - 1));
  }
  for (const msg::EpisodeTrace& t : *traces)
    if (t.uav_xyz_size() != static_cast<int>(3 * T))
      return Status::InvalidArgument(csv.string() + ": UAV " +
                                     std::to_string(t.agent() + 1) +
                                     " is not at every step");
  return Status::Ok();
}

// trace.csv of a run (gamatr-train --trace: "step,kind,id,x,y,z,uav" rows,
// ids and uav 1-based) -> one EpisodeTrace per UAV, worker 0, tagged with
// the run's last iteration. Its episode_reward is 0: the file does not
// hold it.
Status ImportTrace(const fs::path& csv, const std::string& run,
                   int64_t iteration, Recorder* r, ImportStats* stats) {
  TraceRows rows;
  GAMATR_RETURN_IF_ERROR(ReadTraceRows(csv, &rows));
  std::vector<msg::EpisodeTrace> traces(rows.M);
  for (int m = 0; m < rows.M; ++m) {
    msg::EpisodeTrace& t = traces[m];
    t.set_run(run);
    t.set_agent(static_cast<uint32_t>(m));
    t.set_iteration(iteration);
    t.set_num_gus(static_cast<uint32_t>(rows.N));
    t.mutable_pairing()->assign(rows.steps.size() * rows.N, '\0');
  }
  GAMATR_RETURN_IF_ERROR(BuildTraces(csv, rows, &traces));
  for (const msg::EpisodeTrace& t : traces)
    GAMATR_RETURN_IF_ERROR(r->RecordTrace(t));
  ++stats->traces;
  return Status::Ok();
}

// episodes.csv of a run (gamatr-train --episodes-csv: iteration, episode,
// env, reward_uav<m>) -> the sims' episode_reward metrics of worker 0, one
// per env, episode and UAV, so the episodes table (the box plots) holds
// every training episode.
Status ImportEpisodes(const fs::path& csv, const std::string& run, Recorder* r,
                      ImportStats* stats) {
  std::ifstream in(csv);
  if (!in) return Status::IoError(csv.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || line.rfind("iteration,episode,env,", 0) != 0)
    return Status::InvalidArgument(
        csv.string() + ": header is not iteration,episode,env,reward_uav...");
  const std::vector<std::string> header = SplitCsv(line);
  for (size_t c = 3; c < header.size(); ++c) {
    if (header[c] != "reward_uav" + std::to_string(c - 2))
      return Status::InvalidArgument(csv.string() + ": header column '" +
                                     header[c] + "' is not reward_uav" +
                                     std::to_string(c - 2));
  }
  std::vector<msg::Metric> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const std::vector<std::string> c = SplitCsv(line);
    const std::string where = csv.string() + ":" + std::to_string(n);
    double v[3] = {0, 0, 0};
    bool ok = c.size() == header.size();
    for (int k = 0; ok && k < 3; ++k)
      ok = ParseDouble(c[k], &v[k]) && v[k] >= 0 &&
           v[k] == static_cast<double>(static_cast<int64_t>(v[k]));
    if (!ok)
      return Status::InvalidArgument(where + ": not an episode row: '" + line +
                                     "'");
    for (size_t k = 3; k < c.size(); ++k) {
      double reward = 0;
      if (!ParseDouble(c[k], &reward))
        return Status::InvalidArgument(where + ": " + header[k] + " '" + c[k] +
                                       "' is not a number");
      const int uav = static_cast<int>(k - 2);
      msg::Metric m;
      m.set_source("sim/0/" + std::to_string(uav - 1));
      m.set_name(mt::kEpisodeReward);
      m.set_step(static_cast<int64_t>(v[1]));
      m.set_value(reward);
      auto& l = *m.mutable_labels();
      l[lb::kRun] = run;
      l[lb::kWorker] = "0";
      l[lb::kEnv] = std::to_string(static_cast<int64_t>(v[2]));
      l[lb::kUav] = std::to_string(uav);
      rows.push_back(std::move(m));
    }
  }
  std::vector<const msg::Metric*> ptrs;
  for (const msg::Metric& m : rows) ptrs.push_back(&m);
  GAMATR_RETURN_IF_ERROR(r->RecordMetrics(ptrs));
  stats->episodes += static_cast<int64_t>(rows.size());
  return Status::Ok();
}

}  // namespace

Status ImportGrid(const std::string& grid_dir, Recorder* r,
                  ImportStats* stats) {
  *stats = ImportStats{};
  const fs::path runs = fs::path(grid_dir) / "runs";
  std::error_code ec;
  if (!fs::is_directory(runs, ec)) {
    return Status::InvalidArgument("--grid: " + runs.string() +
                                   " is not a directory (an experiment "
                                   "grid's --out has runs/)");
  }
  std::vector<fs::path> scenarios, algos, seeds;
  auto sorted_dirs = [](const fs::path& p) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(p))
      if (e.is_directory()) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  };
  for (const fs::path& sc : sorted_dirs(runs)) {
    for (const fs::path& al : sorted_dirs(sc)) {
      for (const fs::path& sd : sorted_dirs(al)) {
        const std::string name = sd.filename().string();
        if (name.size() < 2 || name[0] != 's') continue;
        const fs::path csv = sd / "train.csv";
        if (!fs::exists(csv)) continue;
        int64_t last = 0;
        GAMATR_RETURN_IF_ERROR(ImportRun(csv, sc.filename().string(),
                                         al.filename().string(), name.substr(1),
                                         r, stats, &last));
        const std::string run_name =
            sc.filename().string() + "/" + al.filename().string() + "/" + name;
        const fs::path episodes = sd / "episodes.csv";
        if (fs::exists(episodes))
          GAMATR_RETURN_IF_ERROR(ImportEpisodes(episodes, run_name, r, stats));
        const fs::path trace = sd / "trace.csv";
        if (fs::exists(trace)) {
          GAMATR_RETURN_IF_ERROR(ImportTrace(trace,
                                             sc.filename().string() + "/" +
                                                 al.filename().string() + "/" +
                                                 name,
                                             last, r, stats));
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace gamatr::monitor
