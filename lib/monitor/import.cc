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
                 ImportStats* stats) {
  std::ifstream in(csv);
  if (!in) return Status::IoError(csv.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line))
    return Status::InvalidArgument(csv.string() + ": empty, no header");
  const std::vector<std::string> header = SplitCsv(line);
  int it_col = -1;
  std::vector<std::pair<int, int>> uav_cols;  // (column, uav)
  for (size_t c = 0; c < header.size(); ++c) {
    if (header[c] == "iteration") it_col = static_cast<int>(c);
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
    for (const auto& [c, uav] : uav_cols) {
      double v = 0;
      if (!ParseDouble(cells[c], &v)) {
        return Status::InvalidArgument(csv.string() + ":" + std::to_string(n) +
                                       ": " + header[c] + " '" + cells[c] +
                                       "' is not a number");
      }
      msg::Metric m;
      m.set_source(mt::kLearner);
      m.set_name(mt::kMeanEpisodeReward);
      m.set_step(static_cast<int64_t>(it));
      m.set_value(v);
      auto& l = *m.mutable_labels();
      l[lb::kRun] = run;
      l[lb::kAlgo] = algo;
      l[lb::kScenario] = scenario;
      l[lb::kSeed] = seed;
      l[lb::kUav] = std::to_string(uav);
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
        GAMATR_RETURN_IF_ERROR(ImportRun(csv, sc.filename().string(),
                                         al.filename().string(), name.substr(1),
                                         r, stats));
      }
    }
  }
  return Status::Ok();
}

}  // namespace gamatr::monitor
