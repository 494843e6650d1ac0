#include "grid.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/fields.h"
#include "common/process.h"
#include "config/config.h"
#include "rl/rollout.h"

namespace gamatr::experiment {

using tool::Check;
using tool::Failure;

const std::vector<std::string> kAlgos = {
    "ippo", "matr", "hatrpo", "graph-matr", "attention-matr", "ga-matr"};
const std::vector<std::string> kPolicies = {"random", "nearest", "greedy",
                                            "greedy-search"};

std::vector<std::string> CostliestFirst(const std::vector<std::string>& algos) {
  // Process seconds per paper-2x8 run of the 5-seed grid, rounded.
  auto cost = [](const std::string& a) {
    if (a == "ga-matr") return 4;
    if (a == "graph-matr") return 3;
    if (a == "attention-matr") return 2;
    return 1;
  };
  std::vector<std::string> out = algos;
  std::stable_sort(out.begin(), out.end(),
                   [&](const std::string& x, const std::string& y) {
                     return cost(x) > cost(y);
                   });
  return out;
}

std::string Grid::Text() const {
  std::ostringstream o;
  o << "scenarios=" << Join(scenarios) << "\nalgos=" << Join(algos)
    << "\nseeds=";
  for (size_t i = 0; i < seeds.size(); ++i) o << (i ? "," : "") << seeds[i];
  o << "\nepisodes=" << episodes << "\nenvs=" << envs << "\n";
  if (workers > 0) o << "workers=" << workers << "\n";
  for (const auto& s : sets) o << "set=" << s << "\n";
  return o.str();
}

bool Grid::Extends(const Grid& old) const {
  auto holds = [](const auto& big, const auto& small) {
    for (const auto& x : small) {
      if (std::find(big.begin(), big.end(), x) == big.end()) return false;
    }
    return true;
  };
  return episodes == old.episodes && envs == old.envs &&
         workers == old.workers && sets == old.sets &&
         holds(scenarios, old.scenarios) && holds(algos, old.algos) &&
         holds(seeds, old.seeds);
}

namespace {

// A grid file's integer: the whole value must parse (usage error naming the
// key otherwise).
void ParseGridInt(const std::string& where, const char* key,
                  const std::string& value, int* out) {
  const Status s = ParseIntField(key, value, out);
  if (!s.ok()) throw Failure{2, where + ": " + s.message()};
}

}  // namespace

Grid Grid::Parse(const std::string& text, const std::string& where) {
  for (unsigned char c : text) {
    if (c < 0x20 && c != '\n' && c != '\t' && c != '\r')
      throw Failure{2, where + ": not a grid file (binary content)"};
  }
  Grid g;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string k = line.substr(0, eq), v = line.substr(eq + 1);
    if (k == "scenarios")
      g.scenarios = SplitComma(v);
    else if (k == "algos")
      g.algos = SplitComma(v);
    else if (k == "seeds")
      g.seeds = ParseSeeds(v);
    else if (k == "episodes")
      ParseGridInt(where, "episodes", v, &g.episodes);
    else if (k == "envs")
      ParseGridInt(where, "envs", v, &g.envs);
    else if (k == "workers")
      ParseGridInt(where, "workers", v, &g.workers);
    else if (k == "set")
      g.sets.push_back(v);
    else
      throw Failure{2, where + ": unknown key '" + k + "'"};
  }
  if (g.scenarios.empty() || g.algos.empty())
    throw Failure{2, where + ": not a grid file"};
  return g;
}

ScenarioPlan Plan(const Grid& g, const std::string& scenario) {
  config::Config cfg;
  for (const auto& s : g.sets) Check(config::ApplySetFlag(s, &cfg));
  ScenarioPlan p;
  Check(env::MakeParams(scenario, cfg.sections["env"], &p.params)
            .WithContext("scenario " + scenario));
  const auto& train = cfg.sections["train"];
  if (train.count("envs"))
    throw Failure{2, "--set train.envs: use --envs (the grid records it)"};
  // The trainer's default (rl/rollout.h) and check of the rollout length.
  p.rollout_steps = rl::kDefaultRolloutSteps;
  auto r = train.find("rollout_steps");
  Status rs = r == train.end()
                  ? Status::Ok()
                  : ParseIntField("rollout_steps", r->second, &p.rollout_steps);
  if (rs.ok()) rs = rl::CheckRolloutSteps(p.rollout_steps, p.params.T_max);
  if (!rs.ok()) throw Failure{2, "train." + rs.message()};
  const int R = rl::RolloutSteps(p.rollout_steps, p.params.T_max);
  p.window = R;
  // episodes x T_max env-steps in all, envs x R per iteration.
  const int64_t steps = static_cast<int64_t>(g.episodes) * p.params.T_max;
  const int64_t per = static_cast<int64_t>(g.envs) * R;
  p.iterations = (steps + per - 1) / per;
  p.episodes_per_iteration = static_cast<double>(per) / p.params.T_max;
  return p;
}

int IterationsOfEpisodes(const ScenarioPlan& plan, int episodes) {
  return static_cast<int>(
      std::max(5.0, std::ceil(episodes / plan.episodes_per_iteration - 1e-9)));
}

std::string RunDir(const std::string& out, const std::string& scenario,
                   const std::string& method, uint64_t seed) {
  return out + "/runs/" + scenario + "/" + method + "/s" + std::to_string(seed);
}

std::string CurvePath(const Grid& g, const std::string& run_dir) {
  return run_dir + (g.workers > 0 ? "/launch/learner.csv" : "/train.csv");
}

std::string CheckpointPath(const Grid& g, const std::string& run_dir) {
  return run_dir + (g.workers > 0 ? "/launch/checkpoint.pt" : "/ckpt.pt");
}

std::string RunEvalDir(const std::string& run_dir, int episodes) {
  return run_dir + "/eval-e" + std::to_string(episodes);
}

std::string PolicyEvalDir(const std::string& out, const std::string& scenario,
                          const std::string& policy, int episodes) {
  return out + "/runs/" + scenario + "/" + policy + "/eval-e" +
         std::to_string(episodes);
}

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

namespace {

// A seed: decimal digits only (no sign, no spaces), within uint64_t.
bool ParseSeed(const std::string& text, uint64_t* v) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
    return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtoull(text.c_str(), &end, 10);
  return errno == 0 && *end == 0;
}

}  // namespace

std::vector<uint64_t> ParseSeeds(const std::string& s) {
  std::vector<uint64_t> out;
  for (const std::string& part : SplitComma(s)) {
    const auto dash = part.find('-');
    if (dash == std::string::npos || dash == 0) {
      uint64_t v = 0;
      if (!ParseSeed(part, &v))
        throw Failure{2, "--seeds: bad seed '" + part + "'"};
      out.push_back(v);
      continue;
    }
    uint64_t a = 0, b = 0;
    const bool ok = ParseSeed(part.substr(0, dash), &a) &&
                    ParseSeed(part.substr(dash + 1), &b) && a <= b &&
                    b - a < 1000;
    if (!ok) throw Failure{2, "--seeds: bad range '" + part + "'"};
    for (uint64_t v = a; v <= b; ++v) out.push_back(v);
  }
  if (out.empty()) throw Failure{2, "--seeds: no seed"};
  return out;
}

int64_t CsvRows(const std::string& path) {
  std::ifstream in(path);
  int64_t n = -1;  // the header
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ++n;
  return n < 0 ? 0 : n;
}

std::vector<double> CsvColumn(const std::string& path,
                              const std::string& name) {
  std::ifstream in(path);
  std::string header;
  std::vector<double> out;
  if (!std::getline(in, header)) return out;
  int col = -1, i = 0;
  std::stringstream hs(header);
  for (std::string c; std::getline(hs, c, ','); ++i)
    if (c == name) col = i;
  if (col < 0) return out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string c;
    for (int k = 0; k <= col && std::getline(ss, c, ','); ++k) {
    }
    if (!c.empty() && c.back() == '\r') c.pop_back();
    char* end = nullptr;
    const double v = std::strtod(c.c_str(), &end);  // nan where undefined
    if (c.empty() || *end != '\0')
      throw Failure{2,
                    path + ": column " + name + ": not a number: '" + c + "'"};
    out.push_back(v);
  }
  return out;
}

}  // namespace gamatr::experiment
