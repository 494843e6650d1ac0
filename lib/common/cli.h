// The command-line edge every gamatr tool and service shares: CLI11
// parsing whose usage errors exit 2 (CLI11's own codes, e.g. 109 for an
// unknown flag, would leak otherwise) and whose --help exits 0.
// Header-only; include it only in a main.
// Thread safety: call from main only.
#ifndef GAMATR_COMMON_CLI_H_
#define GAMATR_COMMON_CLI_H_

#include <CLI/CLI.hpp>

namespace gamatr::tool {

// The exit code of every usage error (a bad flag, a value that does not
// parse, a missing required option), as for rejected input.
constexpr int kUsageExit = 2;

// Parses argv into `app`. Returns -1 when the run goes on; otherwise the
// exit code main returns: 0 after --help, kUsageExit after a usage error
// (CLI11's message, naming the flag, is printed first).
inline int ParseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kUsageExit;
  }
  return -1;
}

}  // namespace gamatr::tool

#endif  // GAMATR_COMMON_CLI_H_
