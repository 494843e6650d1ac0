// Configuration files and command-line overrides shared by the tools.
//
// A config file is YAML with top-level scalars (e.g. `scenario`, `seed`) and
// sections that map keys to scalars:
//   scenario: paper-2x8
//   env:   { B_total_Hz: 20e6, T_max: 200 }
//   train: { algo: ga-matr }
// Overrides given as `--set SECTION.KEY=VALUE` (or `KEY=VALUE` for the `env`
// section) are applied after the file. Each consumer validates its own
// section's keys and reports unknown ones by name.
// Thread safety: plain values and pure functions.
#ifndef GAMATR_CONFIG_CONFIG_H_
#define GAMATR_CONFIG_CONFIG_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr::config {

using Section = std::map<std::string, std::string>;

struct Config {
  Section top;                              // top-level scalars
  std::map<std::string, Section> sections;  // named sections
};

// Top-level names a config file may hold; anything else is an error.
const std::vector<std::string>& KnownTopLevel();

// Parses the YAML text; `origin` names the source in error messages.
Status ParseConfig(const std::string& yaml_text, const std::string& origin,
                   Config* out);

// Reads and parses a file.
Status LoadConfigFile(const std::string& path, Config* out);

// Applies one "SECTION.KEY=VALUE" / "KEY=VALUE" (section `env`) override, or
// "KEY=VALUE" for a known top-level scalar such as scenario or seed.
Status ApplySetFlag(const std::string& flag, Config* cfg);

// What a tool was told about a run on its command line.
struct RunFlags {
  std::string config_path;                     // --config (empty: none)
  std::vector<std::string> sets;               // --set KEY=VALUE, in order
  std::string scenario;                        // --scenario (empty: not given)
  std::string default_scenario = "paper-2x8";  // the tool's default
  bool seed_given = false;                     // --seed given
  uint64_t seed = 1;                           // its value
};
// The run they describe, with the one precedence every tool uses: a
// command-line flag, then the config file's top-level key (a --set of it
// included), then the default (the tool's scenario, seed 1).
struct ResolvedRun {
  Config config;  // the file with every --set applied
  std::string scenario = "paper-2x8";
  uint64_t seed = 1;
};
Status ResolveRun(const RunFlags& flags, ResolvedRun* out);

}  // namespace gamatr::config

#endif  // GAMATR_CONFIG_CONFIG_H_
