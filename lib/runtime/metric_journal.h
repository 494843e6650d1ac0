// MetricJournal: the learner's published metrics, appended to a file beside
// its checkpoint, so that a restarted learner can publish again what its
// predecessor published but no monitor recorded (a learner's DDS history
// dies with it). Records: u32 key length, key, u32 payload length, the
// serialised msg::Metric (little-endian lengths). A record cut short by a
// kill is dropped when the journal is opened.
// Thread safety: one thread per MetricJournal.
#ifndef GAMATR_RUNTIME_METRIC_JOURNAL_H_
#define GAMATR_RUNTIME_METRIC_JOURNAL_H_

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "gamatr.pb.h"

namespace gamatr::runtime {

class MetricJournal {
 public:
  struct Record {
    std::string key;  // the sample key it was published under
    msg::Metric metric;
  };
  // Opens `path` for appending (created if missing) and reads the records
  // of its last `keep_steps` distinct steps.
  static Status Open(const std::string& path, int keep_steps,
                     std::unique_ptr<MetricJournal>* out);
  ~MetricJournal();
  MetricJournal(const MetricJournal&) = delete;
  MetricJournal& operator=(const MetricJournal&) = delete;

  // A failed append (a full disk) leaves the file as it was before.
  Status Append(const std::string& key, const msg::Metric& m);
  // The records read at Open whose step is > `after`, in journal order.
  std::vector<const Record*> Since(int64_t after) const;
  size_t size() const { return records_.size(); }

 private:
  MetricJournal() = default;
  std::string path_;
  std::vector<Record> records_;
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_METRIC_JOURNAL_H_
