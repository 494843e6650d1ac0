// Recording the bus into a bag and playing a bag back onto the bus.
//
//   BagRecorder rec;
//   GAMATR_RETURN_IF_ERROR(BagRecorder::Start(participant, "run.bag", ro,
//                                             &rec));
//   while (!stop) GAMATR_RETURN_IF_ERROR(rec->Poll(0.2));
//   GAMATR_RETURN_IF_ERROR(rec->Close());
//
// The recorder takes every sample of its topics as it arrives (envelope
// bytes as on the wire, instance-state notifications included) with a
// reader of the topic's own QoS class, so latched history is recorded too
// and the keep-all topics hold their writers back rather than drop. The
// player republishes each row with the topic's QoS class through one
// writer per recorded writer, with the recorded envelope (schema, version,
// payload hash, payload) unchanged, at the recorded receive times divided
// by a rate.
// Thread safety: one thread per BagRecorder; PlayBag is a function.
#ifndef GAMATR_BUS_BAG_IO_H_
#define GAMATR_BUS_BAG_IO_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bus/bag.h"
#include "bus/bus.h"

namespace gamatr::bus {

struct RecordOptions {
  // Base names of the topics to record; empty for every topic of the
  // table.
  std::vector<std::string> topics;
  BagOptions bag;
  // Extra metadata rows (the recorder adds domain, prefix, topics and
  // started_ns).
  std::map<std::string, std::string> metadata;
};

// Per topic: data samples and instance notifications recorded.
struct TopicCounts {
  int64_t samples = 0;
  int64_t notifications = 0;
  int64_t bytes = 0;  // payload bytes of the samples
};

class BagRecorder {
 public:
  // Opens a reader per topic on `p` and creates the bag at `path`.
  static Status Start(Participant& p, const std::string& path,
                      const RecordOptions& options,
                      std::unique_ptr<BagRecorder>* out);
  ~BagRecorder();
  // Waits up to timeout_s for data on any topic, then records all that is
  // available.
  Status Poll(double timeout_s);
  // Records what is still waiting, then closes the bag (clean).
  Status Close();
  const std::map<std::string, TopicCounts>& counts() const { return counts_; }
  const BagWriter& bag() const { return *bag_; }

 private:
  BagRecorder() = default;
  Status TakeAll();
  std::vector<std::unique_ptr<RawReader>> readers_;
  std::vector<std::string> names_;
  Entity waitset_;
  std::unique_ptr<BagWriter> bag_;
  std::map<std::string, TopicCounts> counts_;
  std::vector<BagMessage> take_;  // one take's rows, reused
  bool closed_ = false;
};

struct PlayOptions {
  // Playback speed: the gap between two rows is the recorded gap / rate;
  // 0 publishes as fast as the bus takes it. Default 1.
  double rate = 1.0;
  // Base names to play; empty for every recorded topic.
  std::vector<std::string> topics;
  // Play the bag this many times (>= 1).
  int loops = 1;
  // Before the first row, wait up to this long for `wait_readers` readers
  // of each played topic (0: do not wait).
  int wait_readers = 0;
  double wait_timeout_s = 10.0;
  // At the end, wait up to this long for every reader to acknowledge.
  double drain_timeout_s = 10.0;
  Status Validate() const;
};

struct PlayStats {
  std::map<std::string, TopicCounts> published;
  int64_t not_replayed = 0;  // rows of a schema this build cannot publish
  BagReadStats read;
  // |actual - scheduled| publication time per row, ns (rate > 0 only):
  // median and 99th percentile.
  double timing_error_median_ns = 0;
  double timing_error_p99_ns = 0;
};

// Plays `bag` onto `p`. Stops between rows once `stopped` (if set) returns
// true.
Status PlayBag(Participant& p, BagReader& bag, const PlayOptions& options,
               const std::function<bool()>& stopped, PlayStats* stats);

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_BAG_IO_H_
