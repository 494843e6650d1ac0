// EpochFile: the learner epoch of a run, kept beside its checkpoint
// (<checkpoint>.epoch) and read and written only under an exclusive
// flock(2) of that file, so that of the learners sharing the checkpoint's
// filesystem exactly one holds the newest epoch at any time.
//
// A learner that becomes the active one claims the next epoch (Claim); it
// writes a checkpoint only while the file still names it (IfCurrent), so a
// learner that was superseded without noticing yet (a partition, a pause)
// never overwrites its successor's checkpoint. The file is one line,
// "<epoch> <learner instance>".
// Thread safety: none needed beyond the lock; each call opens the file.
#ifndef GAMATR_RUNTIME_EPOCH_FILE_H_
#define GAMATR_RUNTIME_EPOCH_FILE_H_

#include <cstdint>
#include <functional>
#include <string>

#include "common/status.h"

namespace gamatr::runtime {

class EpochFile {
 public:
  explicit EpochFile(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }

  // The next epoch, max(the file's epoch, at_least) + 1, written with
  // `instance` as its holder.
  Status Claim(uint64_t at_least, const std::string& instance,
               uint64_t* epoch) const;
  // Runs `f` under the lock if the file still holds (epoch, instance);
  // otherwise sets *current to false and does not run it.
  Status IfCurrent(uint64_t epoch, const std::string& instance,
                   const std::function<Status()>& f, bool* current) const;
  // The file's epoch and holder (0 and "" if the file does not exist).
  Status Read(uint64_t* epoch, std::string* instance) const;

 private:
  std::string path_;
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_EPOCH_FILE_H_
