#include "env/eval_case.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "env/channel.h"
#include "env/params.h"

namespace gamatr::env {
namespace {

using nlohmann::json;

// An input error, thrown inside this unit and returned as a Status.
struct CaseError {
  std::string msg;
};
[[noreturn]] void Fail(const std::string& msg) { throw CaseError{msg}; }
void Check(const Status& s) {
  if (!s.ok()) Fail(s.message());
}

double NumberAt(const json& j, const std::string& where) {
  if (!j.is_number()) Fail(where + ": expected a number");
  double v = j.get<double>();
  if (!std::isfinite(v)) Fail(where + ": must be finite");
  return v;
}

const json& ArrayField(const json& c, const char* name) {
  if (!c.contains(name)) Fail(std::string(name) + ": missing");
  const json& a = c.at(name);
  if (!a.is_array()) Fail(std::string(name) + ": expected an array");
  return a;
}

json ParseObject(const std::string& text) {
  json c;
  try {
    c = json::parse(text);
  } catch (const json::parse_error& e) {
    Fail(std::string("input: not valid JSON: ") + e.what());
  }
  if (!c.is_object()) Fail("input: expected a JSON object");
  static const std::set<std::string> kKnown = {"uavs",
                                               "gus",
                                               "pairing",
                                               "power_option",
                                               "bandwidth_option",
                                               "random_power",
                                               "random_bandwidth",
                                               "params"};
  for (auto it = c.begin(); it != c.end(); ++it) {
    if (!kKnown.count(it.key())) Fail(it.key() + ": unknown field");
  }
  return c;
}

// The case's "params" over the defaults (M and N are set by the caller).
EnvParams ParseParams(const json& c) {
  EnvParams p;
  if (!c.contains("params")) return p;
  const json& jp = c.at("params");
  if (!jp.is_object()) Fail("params: expected an object");
  static const std::set<std::string> kParams = {
      "P_total_dBm", "B_total_Hz", "f_c", "eta_LoS_dB", "n0",     "b_min_Hz",
      "p_min_frac",  "alpha",      "c1",  "c2",         "lambda", "reward"};
  for (auto it = jp.begin(); it != jp.end(); ++it) {
    if (!kParams.count(it.key()))
      Fail("params." + it.key() + ": unknown parameter");
    if (it.key() == "reward") {
      if (!it.value().is_string())
        Fail("params.reward: expected \"paper\" or \"system\"");
      Check(ApplyOverride("reward", it.value().get<std::string>(), &p)
                .WithContext("params"));
      continue;
    }
    double v = NumberAt(it.value(), "params." + it.key());
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    Check(ApplyOverride(it.key(), buf, &p).WithContext("params"));
  }
  return p;
}

// `width` coordinates per entry of the array `a` ("uavs" or "gus").
std::vector<double> ParsePositions(const json& a, const char* name, int width,
                                   const char* shape) {
  std::vector<double> pos(width * a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const json& e = a[i];
    std::string w = std::string(name) + "[" + std::to_string(i) + "]";
    if (!e.is_array() || static_cast<int>(e.size()) != width)
      Fail(w + ": expected " + shape);
    for (int k = 0; k < width; ++k) pos[width * i + k] = NumberAt(e[k], w);
  }
  return pos;
}

// The per-UAV array `name` (one entry per UAV), or nullptr if absent and
// not required.
const json* PerUav(const json& c, const char* name, bool required, int M) {
  if (!c.contains(name)) {
    if (required) Fail(std::string(name) + ": missing");
    return nullptr;
  }
  const json& a = c.at(name);
  if (!a.is_array() || static_cast<int>(a.size()) != M) {
    Fail(std::string(name) + ": expected an array with one entry per UAV (" +
         std::to_string(M) + ")");
  }
  return &a;
}

// Each UAV's GU indices: every GU at most once, every UAV at least one.
std::vector<std::vector<int>> ParsePairing(const json& pairing, int M, int N) {
  std::vector<int> owner(N, -1);
  std::vector<std::vector<int>> pair(M);
  for (int m = 0; m < M; ++m) {
    std::string w = "pairing[" + std::to_string(m) + "]";
    if (!pairing[m].is_array()) Fail(w + ": expected a list of GU indices");
    if (pairing[m].empty())
      Fail(w + ": UAV " + std::to_string(m) + " serves no GU");
    for (const json& jn : pairing[m]) {
      if (!jn.is_number_integer()) Fail(w + ": GU index must be an integer");
      long long n = jn.get<long long>();
      if (n < 0 || n >= N) {
        Fail(w + ": GU index " + std::to_string(n) + " out of range [0, " +
             std::to_string(N) + ")");
      }
      if (owner[n] != -1) {
        Fail(w + ": GU " + std::to_string(n) +
             " is paired twice (also with UAV " + std::to_string(owner[n]) +
             ")");
      }
      owner[n] = m;
      pair[m].push_back(static_cast<int>(n));
    }
  }
  return pair;
}

// UAV m's allocation option in `a` (1-4).
AllocOption ParseOption(const json& a, const char* name, int m) {
  std::string w = std::string(name) + "[" + std::to_string(m) + "]";
  if (!a[m].is_number_integer()) Fail(w + ": expected an integer 1-4");
  int v = a[m].get<int>();
  if (v < 1 || v > 4) Fail(w + ": must be 1-4 (got " + std::to_string(v) + ")");
  return static_cast<AllocOption>(v);
}

// UAV m's uniform draws for its s GUs where option `o` needs them (0.5
// where it does not).
std::vector<double> ParseDraws(const json* a, const char* name, AllocOption o,
                               int m, int s) {
  std::vector<double> u(s, 0.5);
  bool needed = o == AllocOption::kRandom || o == AllocOption::kMixed;
  if (!needed) return u;
  std::string w = std::string(name) + "[" + std::to_string(m) + "]";
  if (!a)
    Fail(std::string(name) + ": missing (needed by option " +
         std::to_string(static_cast<int>(o)) + " of UAV " + std::to_string(m) +
         ")");
  const json& v = (*a)[m];
  if (!v.is_array() || static_cast<int>(v.size()) != s)
    Fail(w + ": expected " + std::to_string(s) + " draws, one per paired GU");
  for (int i = 0; i < s; ++i) {
    u[i] = NumberAt(v[i], w);
    if (!(u[i] > 0 && u[i] <= 1)) Fail(w + ": draws must be in (0, 1]");
  }
  return u;
}

void Eval(const std::string& text, std::string* result) {
  const json c = ParseObject(text);
  EnvParams p = ParseParams(c);
  const json& uavs = ArrayField(c, "uavs");
  const json& gus = ArrayField(c, "gus");
  const int M = static_cast<int>(uavs.size());
  const int N = static_cast<int>(gus.size());
  if (M < 1) Fail("uavs: need at least one UAV");
  p.M = M;
  p.N = N;
  // Positions in the case need not lie in the default area.
  Check(p.Validate().WithContext("params"));
  const std::vector<double> upos = ParsePositions(uavs, "uavs", 3, "[x, y, z]");
  const std::vector<double> gpos = ParsePositions(gus, "gus", 2, "[x, y]");
  const json& pairing = *PerUav(c, "pairing", true, M);
  const json& popt = *PerUav(c, "power_option", true, M);
  const json& bopt = *PerUav(c, "bandwidth_option", true, M);
  const json* rp = PerUav(c, "random_power", false, M);
  const json* rb = PerUav(c, "random_bandwidth", false, M);
  const std::vector<std::vector<int>> pair = ParsePairing(pairing, M, N);

  ChannelConsts k(p);
  json rates = json::array(), rewards = json::array();
  std::vector<double> means(M), stds(M);
  std::vector<int> counts(M);
  for (int m = 0; m < M; ++m) {
    const int s = static_cast<int>(pair[m].size());
    const AllocOption po = ParseOption(popt, "power_option", m);
    const AllocOption bo = ParseOption(bopt, "bandwidth_option", m);
    std::vector<double> up = ParseDraws(rp, "random_power", po, m, s);
    std::vector<double> ub = ParseDraws(rb, "random_bandwidth", bo, m, s);
    std::vector<double> gxy(2 * s), work(4 * s), r(s);
    for (int i = 0; i < s; ++i) {
      gxy[2 * i] = gpos[2 * pair[m][i]];
      gxy[2 * i + 1] = gpos[2 * pair[m][i] + 1];
    }
    UavRatesResult res = UavRates(p, k, &upos[3 * m], gxy.data(), s, po, bo,
                                  up.data(), ub.data(), work.data(), r.data());
    rates.push_back(r);
    rewards.push_back(res.reward);
    means[m] = res.mean_mbps;
    stds[m] = res.std_mbps;
    counts[m] = s;
  }
  if (p.system_reward()) {
    // Every UAV gets the mean minus lambda times the std over all N GUs.
    const double r =
        SystemReward(means.data(), stds.data(), counts.data(), M, p.lambda);
    for (auto& v : rewards) v = r;
  }
  json out = {{"rates_mbps", rates}, {"reward", rewards}};
  *result = out.dump();
}

}  // namespace

Status EvalCase(const std::string& text, std::string* result) {
  try {
    Eval(text, result);
  } catch (const CaseError& e) {
    return Status::InvalidArgument(e.msg);
  } catch (const json::exception& e) {
    return Status::InvalidArgument(std::string("input: ") + e.what());
  }
  return Status::Ok();
}

}  // namespace gamatr::env
