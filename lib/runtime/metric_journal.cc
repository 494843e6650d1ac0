#include "runtime/metric_journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>

namespace gamatr::runtime {

namespace {

void PutU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
}

bool GetU32(const std::string& in, size_t* pos, uint32_t* v) {
  if (in.size() - *pos < 4) return false;
  *v = 0;
  for (int i = 0; i < 4; ++i)
    *v |= static_cast<uint32_t>(static_cast<uint8_t>(in[*pos + i])) << (8 * i);
  *pos += 4;
  return true;
}

}  // namespace

Status MetricJournal::Open(const std::string& path, int keep_steps,
                           std::unique_ptr<MetricJournal>* out) {
  std::unique_ptr<MetricJournal> j(new MetricJournal);
  j->path_ = path;
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    if (in) bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::vector<Record> all;
  size_t pos = 0, good = 0;
  for (;;) {
    uint32_t klen = 0, mlen = 0;
    if (!GetU32(bytes, &pos, &klen) || bytes.size() - pos < klen) break;
    std::string key = bytes.substr(pos, klen);
    pos += klen;
    if (!GetU32(bytes, &pos, &mlen) || bytes.size() - pos < mlen) break;
    Record r;
    r.key = std::move(key);
    if (!r.metric.ParseFromArray(bytes.data() + pos, static_cast<int>(mlen)))
      break;
    pos += mlen;
    good = pos;
    all.push_back(std::move(r));
  }
  // A record cut short by a kill: appends continue after the last whole one.
  if (good < bytes.size() && ::truncate(path.c_str(), static_cast<off_t>(good)))
    return Status::IoError("metrics journal " + path + ": cannot truncate");
  std::set<int64_t> steps;
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    steps.insert(it->metric.step());
    if (static_cast<int>(steps.size()) > keep_steps) break;
  }
  const int64_t first = static_cast<int>(steps.size()) > keep_steps
                            ? *std::next(steps.begin())
                            : (steps.empty() ? 0 : *steps.begin());
  for (auto& r : all)
    if (r.metric.step() >= first) j->records_.push_back(std::move(r));
  {
    std::FILE* f = std::fopen(path.c_str(), "ab");
    if (!f) return Status::IoError("metrics journal " + path + ": cannot open");
    std::fclose(f);
  }
  *out = std::move(j);
  return Status::Ok();
}

MetricJournal::~MetricJournal() = default;

Status MetricJournal::Append(const std::string& key, const msg::Metric& m) {
  std::string rec;
  PutU32(&rec, static_cast<uint32_t>(key.size()));
  rec += key;
  const std::string bytes = m.SerializeAsString();
  PutU32(&rec, static_cast<uint32_t>(bytes.size()));
  rec += bytes;
  // Opened for each record, so that no descriptor stays open on the
  // checkpoint's file system between writes (it may be remounted
  // read-only, and back).
  const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
  if (fd < 0)
    return Status::IoError("metrics journal " + path_ +
                           ": cannot open: " + std::strerror(errno));
  const off_t before = ::lseek(fd, 0, SEEK_END);
  size_t done = 0;
  int err = 0;
  while (done < rec.size()) {
    const ssize_t n = ::write(fd, rec.data() + done, rec.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<size_t>(n);
  }
  // A record written in part is cut off again, so that the journal stays
  // whole for the next append (a full disk that frees up).
  const bool cut = err == 0 || (before >= 0 && ::ftruncate(fd, before) == 0);
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0)
    return Status::IoError("metrics journal " + path_ +
                           ": write failed: " + std::strerror(err) +
                           (cut ? "" : "; its last record may be cut short"));
  return Status::Ok();
}

std::vector<const MetricJournal::Record*> MetricJournal::Since(
    int64_t after) const {
  std::vector<const Record*> out;
  for (const auto& r : records_)
    if (r.metric.step() > after) out.push_back(&r);
  return out;
}

}  // namespace gamatr::runtime
