#include "runtime/progress.h"

#include <filesystem>

#include "common/csv_rows.h"

namespace gamatr::runtime {

Status ProgressLog::Open(const std::string& csv_path, int iterations,
                         std::unique_ptr<ProgressLog>* out) {
  std::FILE* csv = nullptr;
  bool fresh = false;
  if (!csv_path.empty()) {
    fresh = !std::filesystem::exists(csv_path) ||
            std::filesystem::file_size(csv_path) == 0;
    csv = std::fopen(csv_path.c_str(), "a");
    if (!csv) return Status::IoError(csv_path + ": cannot open for writing");
  }
  out->reset(new ProgressLog(csv_path, csv, fresh, iterations));
  return Status::Ok();
}

ProgressLog::ProgressLog(std::string path, std::FILE* csv, bool header_pending,
                         int iterations)
    : path_(std::move(path)),
      csv_(csv),
      header_pending_(header_pending),
      iterations_(iterations) {}

ProgressLog::~ProgressLog() {
  if (csv_) std::fclose(csv_);
}

Status ProgressLog::Record(const IterationReport& r, std::FILE* out) {
  const bool resumed = r.iteration != last_iteration_ + 1;
  if (csv_ && resumed) {
    std::fclose(csv_);
    csv_ = nullptr;
    header_pending_ = !std::filesystem::exists(path_) ||
                      std::filesystem::file_size(path_) == 0;
    if (!header_pending_)
      GAMATR_RETURN_IF_ERROR(TrimCsvRows(path_, r.iteration - 1, nullptr));
    csv_ = std::fopen(path_.c_str(), "a");
    if (!csv_) return Status::IoError(path_ + ": cannot open for writing");
  }
  if (resumed) {
    // The ETA counts from here, at the pace so far (if any).
    if (first_iteration_ >= 0) {
      t0_ = std::chrono::steady_clock::now() -
            std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                std::chrono::duration<double>(per_iter_));
    }
    first_iteration_ = r.iteration - 1;
  }
  last_iteration_ = r.iteration;
  if (csv_) {
    if (header_pending_) {
      std::fprintf(csv_,
                   "iteration,version,groups,sims,samples_per_s,seconds,"
                   "collect_seconds,env_steps");
      for (size_t m = 0; m < r.mean_episode_reward.size(); ++m)
        std::fprintf(csv_, ",reward_uav%zu", m + 1);
      std::fprintf(csv_, "\n");
      header_pending_ = false;
    }
    std::fprintf(csv_, "%lld,%lld,%d,%d,%.1f,%.3f,%.4f,%lld",
                 static_cast<long long>(r.iteration),
                 static_cast<long long>(r.version), r.groups, r.sims,
                 r.samples_per_s, r.seconds, r.collect_seconds,
                 static_cast<long long>(r.env_steps));
    for (double x : r.mean_episode_reward) std::fprintf(csv_, ",%.3f", x);
    std::fprintf(csv_, "\n");
    if (std::fflush(csv_) != 0 || std::ferror(csv_))
      return Status::IoError(path_ + ": write failed");
  }
  // The ETA from this process's own pace (a resumed run starts counting
  // at its first iteration).
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_)
          .count();
  const double per_iter =
      elapsed / static_cast<double>(r.iteration - first_iteration_);
  const double eta = per_iter * static_cast<double>(iterations_ - r.iteration);
  per_iter_ = per_iter;
  std::fprintf(
      out,
      "iter %lld/%d  version %lld  groups %d  sims %d  samples/s %.0f  "
      "reward",
      static_cast<long long>(r.iteration), iterations_,
      static_cast<long long>(r.version), r.groups, r.sims, r.samples_per_s);
  for (double x : r.mean_episode_reward) std::fprintf(out, " %.1f", x);
  std::fprintf(out, "  ETA %.0fs\n", eta);
  std::fflush(out);
  return Status::Ok();
}

}  // namespace gamatr::runtime
