#include "config/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace gamatr::config {

namespace {
const std::vector<std::string>& TopScalars() {
  static const std::vector<std::string> k = {"scenario", "seed", "run"};
  return k;
}
const std::vector<std::string>& SectionNames() {
  static const std::vector<std::string> k = {"env", "train",   "learner",
                                             "sim", "monitor", "bus"};
  return k;
}
bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}
std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}
}  // namespace

const std::vector<std::string>& KnownTopLevel() {
  static const std::vector<std::string> all = [] {
    std::vector<std::string> v = TopScalars();
    v.insert(v.end(), SectionNames().begin(), SectionNames().end());
    return v;
  }();
  return all;
}

Status ParseConfig(const std::string& text, const std::string& origin,
                   Config* out) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument(origin + ": YAML parse error at line " +
                                   std::to_string(e.mark.line + 1) + ": " +
                                   e.msg);
  }
  Config cfg;
  if (root.IsNull()) {
    *out = cfg;
    return Status::Ok();
  }
  if (!root.IsMap()) {
    return Status::InvalidArgument(origin + ": top level must be a mapping");
  }
  for (const auto& kv : root) {
    if (!kv.first.IsScalar())
      return Status::InvalidArgument(origin + ": a key must be a scalar");
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (cfg.top.count(key) || cfg.sections.count(key))
      return Status::InvalidArgument(origin + ": " + key + ": duplicate key");
    if (Contains(TopScalars(), key)) {
      if (!v.IsScalar()) {
        return Status::InvalidArgument(origin + ": " + key +
                                       ": must be a scalar");
      }
      cfg.top[key] = v.as<std::string>();
    } else if (Contains(SectionNames(), key)) {
      if (v.IsNull()) {
        cfg.sections[key];  // present, empty
        continue;
      }
      if (!v.IsMap()) {
        return Status::InvalidArgument(origin + ": " + key +
                                       ": must be a mapping");
      }
      Section& sec = cfg.sections[key];
      for (const auto& e : v) {
        if (!e.first.IsScalar()) {
          return Status::InvalidArgument(origin + ": " + key +
                                         ": a key must be a scalar");
        }
        const std::string k = e.first.as<std::string>();
        if (!e.second.IsScalar()) {
          return Status::InvalidArgument(origin + ": " + key + "." + k +
                                         ": must be a scalar");
        }
        if (sec.count(k)) {
          return Status::InvalidArgument(origin + ": " + key + "." + k +
                                         ": duplicate key");
        }
        sec[k] = e.second.as<std::string>();
      }
    } else {
      return Status::InvalidArgument(
          origin + ": " + key +
          ": unknown key (known: " + Join(KnownTopLevel()) + ")");
    }
  }
  *out = cfg;
  return Status::Ok();
}

Status LoadConfigFile(const std::string& path, Config* out) {
  std::ifstream in(path);
  if (!in) return Status::IoError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  GAMATR_RETURN_IF_ERROR(ParseConfig(ss.str(), path, out));
  if (out->top.empty() && out->sections.empty())
    return Status::InvalidArgument(path + ": empty config file");
  return Status::Ok();
}

Status ApplySetFlag(const std::string& flag, Config* cfg) {
  auto eq = flag.find('=');
  if (eq == std::string::npos || eq == 0) {
    return Status::InvalidArgument("--set " + flag +
                                   ": expected KEY=VALUE or SECTION.KEY=VALUE");
  }
  std::string key = flag.substr(0, eq), value = flag.substr(eq + 1);
  auto dot = key.find('.');
  if (dot == std::string::npos) {
    if (Contains(TopScalars(), key)) {
      cfg->top[key] = value;
    } else {
      cfg->sections["env"][key] = value;
    }
    return Status::Ok();
  }
  std::string sec = key.substr(0, dot), k = key.substr(dot + 1);
  if (!Contains(SectionNames(), sec)) {
    return Status::InvalidArgument(
        "--set " + flag + ": " + sec +
        ": unknown section (known: " + Join(SectionNames()) + ")");
  }
  if (k.empty()) {
    return Status::InvalidArgument("--set " + flag + ": empty key");
  }
  cfg->sections[sec][k] = value;
  return Status::Ok();
}

Status ResolveRun(const RunFlags& f, ResolvedRun* out) {
  *out = ResolvedRun{};
  out->scenario = f.default_scenario;
  if (!f.config_path.empty())
    GAMATR_RETURN_IF_ERROR(LoadConfigFile(f.config_path, &out->config));
  for (const auto& s : f.sets)
    GAMATR_RETURN_IF_ERROR(ApplySetFlag(s, &out->config));
  Section& top = out->config.top;
  if (!f.scenario.empty())
    out->scenario = f.scenario;
  else if (top.count("scenario"))
    out->scenario = top["scenario"];
  if (f.seed_given) {
    out->seed = f.seed;
  } else if (top.count("seed")) {
    const std::string& v = top["seed"];
    char* end = nullptr;
    errno = 0;
    const unsigned long long x = std::strtoull(v.c_str(), &end, 10);
    if (v.empty() || v[0] == '-' || *end != '\0' || errno != 0) {
      return Status::InvalidArgument(
          "seed: expected a non-negative integer, got '" + v + "'");
    }
    out->seed = x;
  }
  return Status::Ok();
}

}  // namespace gamatr::config
