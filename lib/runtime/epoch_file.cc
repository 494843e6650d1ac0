#include "runtime/epoch_file.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>

namespace gamatr::runtime {
namespace {

constexpr size_t kRecordBytes = 128;

// An open, exclusively locked descriptor of the epoch file.
class Locked {
 public:
  ~Locked() {
    if (fd_ >= 0) ::close(fd_);  // releases the lock
  }
  Status Open(const std::string& path, bool create) {
    fd_ =
        ::open(path.c_str(), O_RDWR | O_CLOEXEC | (create ? O_CREAT : 0), 0644);
    if (fd_ < 0) return Error(path, "cannot open");
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno != EINTR) return Error(path, "cannot lock");
    }
    return Status::Ok();
  }
  Status Read(const std::string& path, uint64_t* epoch, std::string* holder) {
    std::string text;
    char buf[256];
    for (off_t off = 0;;) {
      const ssize_t n = ::pread(fd_, buf, sizeof buf, off);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return Error(path, "cannot read");
      if (n == 0) break;
      text.append(buf, static_cast<size_t>(n));
      off += n;
      if (text.size() > 4096)
        return Status::IoError(path + ": not an epoch file (too long)");
    }
    *epoch = 0;
    holder->clear();
    if (text.empty()) return Status::Ok();  // created by this open
    std::istringstream in(text);
    if (!(in >> *epoch >> *holder))
      return Status::IoError(
          path + ": not an epoch file (want \"<epoch> <learner>\")");
    return Status::Ok();
  }
  // One record of a fixed size, written over the old one in place: on a
  // full disk the file's block is already there, and a failed write leaves
  // the file no shorter than its record.
  Status Write(const std::string& path, uint64_t epoch,
               const std::string& holder) {
    std::string line = std::to_string(epoch) + " " + holder;
    if (line.size() < kRecordBytes - 1) line.resize(kRecordBytes - 1, ' ');
    line += '\n';
    size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::pwrite(fd_, line.data() + done, line.size() - done,
                                 static_cast<off_t>(done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return Error(path, "cannot write");
      done += static_cast<size_t>(n);
    }
    if (::ftruncate(fd_, static_cast<off_t>(line.size())) != 0)
      return Error(path, "cannot truncate");
    if (::fsync(fd_) != 0) return Error(path, "cannot sync");
    return Status::Ok();
  }

 private:
  static Status Error(const std::string& path, const char* what) {
    return Status::IoError(path + ": " + what + ": " + std::strerror(errno));
  }
  int fd_ = -1;
};

}  // namespace

Status EpochFile::Claim(uint64_t at_least, const std::string& instance,
                        uint64_t* epoch) const {
  Locked f;
  GAMATR_RETURN_IF_ERROR(f.Open(path_, /*create=*/true));
  uint64_t cur = 0;
  std::string holder;
  GAMATR_RETURN_IF_ERROR(f.Read(path_, &cur, &holder));
  const uint64_t next = std::max(cur, at_least) + 1;
  GAMATR_RETURN_IF_ERROR(f.Write(path_, next, instance));
  *epoch = next;
  return Status::Ok();
}

Status EpochFile::IfCurrent(uint64_t epoch, const std::string& instance,
                            const std::function<Status()>& fn,
                            bool* current) const {
  Locked f;
  GAMATR_RETURN_IF_ERROR(f.Open(path_, /*create=*/false));
  uint64_t cur = 0;
  std::string holder;
  GAMATR_RETURN_IF_ERROR(f.Read(path_, &cur, &holder));
  *current = cur == epoch && holder == instance;
  if (!*current) return Status::Ok();
  return fn();
}

Status EpochFile::Read(uint64_t* epoch, std::string* instance) const {
  if (::access(path_.c_str(), F_OK) != 0) {
    *epoch = 0;
    instance->clear();
    return Status::Ok();
  }
  Locked f;
  GAMATR_RETURN_IF_ERROR(f.Open(path_, /*create=*/false));
  return f.Read(path_, epoch, instance);
}

}  // namespace gamatr::runtime
