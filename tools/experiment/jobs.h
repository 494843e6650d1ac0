// The job runner of gamatr-experiment: child processes N at a time, each
// with its output in a log file, a progress callback every few seconds,
// and a clean stop on SIGINT / SIGTERM (the children are sent SIGTERM and
// waited for, so trainers write their checkpoints).
// Thread safety: RunJobs is called from one thread; it installs the
// process's SIGINT and SIGTERM handlers.
#ifndef GAMATR_TOOLS_EXPERIMENT_JOBS_H_
#define GAMATR_TOOLS_EXPERIMENT_JOBS_H_

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace gamatr::experiment {

struct Job {
  std::string dir;                // created before the start; holds `done`
  std::vector<std::string> argv;  // argv[0]: the executable's path
  std::vector<std::string> env;   // extra NAME=VALUE for the child
  std::string log;                // stdout and stderr
  bool append_log = true;         // false: the log starts over
  // The job succeeded if it exited 0 and, when `curve` is set, that CSV
  // holds at least `rows` data rows. Then `dir/done` is written.
  std::string curve;
  int64_t rows = 0;
  bool counted = true;  // counts in RunStats::finished
  pid_t pid = -1;
};

struct RunStats {
  int finished = 0;  // counted jobs that succeeded
  int failed = 0;
  bool stopped = false;  // a signal stopped the run
};

// Runs `todo` with at most `parallel` at a time. `progress(elapsed_s,
// running, finished)` is called every 5 s and once at the end.
RunStats RunJobs(std::vector<Job>* todo, int parallel,
                 const std::function<void(double, int, int)>& progress);

// "hh:mm:ss", or "--:--:--" for a negative or unknown time.
std::string Hms(double seconds);

}  // namespace gamatr::experiment

#endif  // GAMATR_TOOLS_EXPERIMENT_JOBS_H_
