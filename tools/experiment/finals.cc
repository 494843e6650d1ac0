#include "finals.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace gamatr::experiment {

// Mean over the last `last` rows of a learning curve.
bool FinalOfCsv(const std::string& path, int M, int last, Final* f) {
  f->reward.assign(M, 0.0);
  f->gus.assign(M, 0.0);
  for (int m = 0; m < M; ++m) {
    const std::vector<double> r =
        CsvColumn(path, "reward_uav" + std::to_string(m + 1));
    const std::vector<double> g =
        CsvColumn(path, "gus_uav" + std::to_string(m + 1));
    if (r.empty()) return false;
    const size_t from =
        r.size() > static_cast<size_t>(last) ? r.size() - last : 0;
    for (size_t i = from; i < r.size(); ++i) f->reward[m] += r[i];
    f->reward[m] /= r.size() - from;
    if (g.size() != r.size()) {
      f->gus[m] = std::nan("");
      continue;
    }
    for (size_t i = from; i < g.size(); ++i) f->gus[m] += g[i];
    f->gus[m] /= g.size() - from;
  }
  return true;
}

// "uav k: mean_episode_reward X mean_rate_mbps Y mean_paired_gus G".
bool FinalOfRollout(const std::string& path, int M, Final* f) {
  std::ifstream in(path);
  f->reward.assign(M, 0.0);
  f->gus.assign(M, 0.0);
  int seen = 0;
  for (std::string line; std::getline(in, line);) {
    int k = 0;
    double r = 0, rate = 0, g = 0;
    if (std::sscanf(line.c_str(),
                    "uav %d: mean_episode_reward %lf mean_rate_mbps %lf "
                    "mean_paired_gus %lf",
                    &k, &r, &rate, &g) == 4 &&
        k >= 1 && k <= M) {
      f->reward[k - 1] = r;
      f->gus[k - 1] = g;
      ++seen;
    }
  }
  return seen == M;
}

std::string Cell(const gamatr::MeanCi& c, int decimals) {
  char buf[64];
  if (c.n == 0 || !std::isfinite(c.mean)) return "-";
  if (c.n < 2)
    std::snprintf(buf, sizeof buf, "%.*f", decimals, c.mean);
  else
    std::snprintf(buf, sizeof buf, "%.*f ± %.*f", decimals, c.mean, decimals,
                  c.half_width);
  return buf;
}

std::vector<Final> FinalsOf(const Grid& g, const std::string& out,
                            const std::string& scenario,
                            const std::string& method, int M, int last) {
  const bool policy =
      std::find(kPolicies.begin(), kPolicies.end(), method) != kPolicies.end();
  std::vector<Final> finals;
  for (uint64_t seed : g.seeds) {
    const std::string dir = RunDir(out, scenario, method, seed);
    Final f;
    const bool ok = policy ? FinalOfRollout(dir + "/rollout.txt", M, &f)
                           : (fs::exists(dir + "/done") &&
                              FinalOfCsv(CurvePath(g, dir), M, last, &f));
    if (ok) finals.push_back(std::move(f));
  }
  return finals;
}

}  // namespace gamatr::experiment
