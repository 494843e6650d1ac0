// ProgressLog: the learner service's per-iteration record for people and
// scripts: one CSV row per iteration (appended; the header, with one reward
// column per UAV, is written with the first row of a new file) and one
// progress line with the ETA of the remaining iterations. A row that does
// not follow the last one this log wrote (the first of a resumed learner, or
// of one that took over from another learner writing the same file) drops
// the file's rows of that iteration and later ones (a learner killed between
// its row and its checkpoint writes them again), so the file holds every
// iteration once. Whether the file needs its header is decided then too.
// Thread safety: not thread-safe.
#ifndef GAMATR_RUNTIME_PROGRESS_H_
#define GAMATR_RUNTIME_PROGRESS_H_

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "common/status.h"
#include "runtime/learner_service.h"

namespace gamatr::runtime {

class ProgressLog {
 public:
  // csv_path: empty for no CSV. iterations: the run's total, for the ETA.
  static Status Open(const std::string& csv_path, int iterations,
                     std::unique_ptr<ProgressLog>* out);
  ~ProgressLog();
  ProgressLog(const ProgressLog&) = delete;
  ProgressLog& operator=(const ProgressLog&) = delete;

  // Appends the CSV row and prints the progress line to `out`.
  Status Record(const IterationReport& r, std::FILE* out);

 private:
  ProgressLog(std::string path, std::FILE* csv, bool header_pending,
              int iterations);
  std::string path_;
  std::FILE* csv_;
  bool header_pending_;
  int iterations_;
  int64_t first_iteration_ = -1;  // of this run of consecutive rows
  int64_t last_iteration_ = -1;   // the last row written
  double per_iter_ = 0;           // seconds per iteration so far
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_PROGRESS_H_
