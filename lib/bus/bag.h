// Bags: recordings of what went over the bus, in SQLite files.
//
// A bag is one SQLite file (WAL journal), or, when recorded with a size
// limit, a directory of numbered part files ("0000.db3", "0001.db3", ...)
// read in order as one bag. Each file has three tables:
//
//   metadata(key TEXT PRIMARY KEY, value TEXT)
//     format = "gamatr-bag", format_version, recorder options, the domain
//     and prefix recorded, started_ns / ended_ns (ended_ns and clean = 1
//     only when the recorder closed the bag), messages (the rows committed,
//     updated in each commit's transaction), part.
//   topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE, qos TEXT,
//          schema TEXT, schema_version INTEGER, descriptor BLOB)
//     the topic table at recording time; descriptor is the serialised
//     google.protobuf.FileDescriptorSet of the schema, so that a bag can be
//     read without this build's .proto files.
//   messages(id INTEGER PRIMARY KEY, topic_id INTEGER, recv_ns INTEGER,
//            source_ns INTEGER, writer INTEGER, key TEXT, state INTEGER,
//            schema TEXT, version INTEGER, hash INTEGER, size INTEGER,
//            codec INTEGER, data BLOB)
//     one row per received sample in receive order: the envelope as it was
//     on the wire (nothing is decoded or checked when recording, so
//     rejected samples are recorded too), with its receive time
//     (CLOCK_REALTIME ns), the writer's source time and publication handle,
//     the instance state (0 data, 1 disposed, 2 no writers), and the
//     payload, zstd-compressed when codec = 1 (size is the payload's size
//     before compression).
//
// Errors are values. A row that cannot be decoded (unknown topic id, a
// payload that does not decompress to its size, a bad state) is counted
// and skipped; a damaged file stops at the damage and says so.
// Thread safety: a BagWriter or BagReader is used by one thread at a time.
#ifndef GAMATR_BUS_BAG_H_
#define GAMATR_BUS_BAG_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bus/bus.h"
#include "common/status.h"

namespace gamatr::bus {

// The value of the metadata row `format`.
constexpr const char* kBagFormat = "gamatr-bag";
constexpr int kBagFormatVersion = 1;

// One recorded sample.
struct BagMessage {
  std::string topic;      // base name
  int64_t recv_ns = 0;    // receive time, CLOCK_REALTIME
  int64_t source_ns = 0;  // the writer's source timestamp
  uint64_t writer = 0;    // the writer's publication handle
  std::string key;        // instance key
  InstanceState state = InstanceState::kAlive;  // kAlive: a data sample
  std::string schema;  // the envelope's fields (data samples)
  uint32_t version = 0;
  uint64_t hash = 0;
  std::string payload;
  // Read from a bag: the bytes the row stores for the payload (compressed
  // or not). Ignored by BagWriter::Write.
  int64_t stored_bytes = 0;
};

// A topic as recorded.
struct BagTopic {
  std::string name, qos, schema;
  uint32_t schema_version = 0;
  std::string descriptor;  // serialised FileDescriptorSet
};

struct BagOptions {
  // zstd level of each payload; 0 stores payloads as they are. 1..19.
  int zstd_level = 0;
  // Payloads shorter than this are stored as they are (default 64 B).
  int compress_min_bytes = 64;
  // Compression is judged per topic over windows of compress_probe
  // payloads (default 16): a window that kept more than compress_max_ratio
  // of its bytes (default 0.9) turns the topic's compression off for the
  // next compress_retry payloads (default 256), then it is tried again.
  // float32 policy weights shrink to about 0.93 for most of the
  // compression time; pairing broadcasts and trajectories to 0.56-0.67.
  int compress_probe = 16;
  double compress_max_ratio = 0.9;
  int compress_retry = 256;
  // Start a new part file when the current one reaches this size; 0 (the
  // default) for a single file. At least 1 MiB when set.
  int64_t max_bytes = 0;
  // A transaction is committed after this many rows or this long since the
  // last commit, whichever comes first (defaults 512 rows, 0.2 s): a killed
  // recorder loses at most that.
  int commit_rows = 512;
  double commit_interval_s = 0.2;
  Status Validate() const;
};

// What the topic table says of `topic` (its QoS class name, schema, and
// the schema's FileDescriptorSet); InvalidArgument for an unknown topic.
Status TopicForBag(const std::string& topic, BagTopic* out);

class BagWriter {
 public:
  // Creates the bag at `path` (a file, or the directory of parts when
  // options.max_bytes > 0); the path must not exist. `metadata` rows are
  // written first (keys other than the reserved ones).
  static Status Create(const std::string& path, const BagOptions& options,
                       const std::vector<BagTopic>& topics,
                       const std::map<std::string, std::string>& metadata,
                       std::unique_ptr<BagWriter>* out);
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;
  // Appends a row; the topic must be one given to Create.
  Status Write(const BagMessage& m);
  // Sets a metadata row (in every part from now on).
  Status SetMetadata(const std::string& key, const std::string& value);
  // Commits the open transaction now.
  Status Flush();
  // Commits, marks the bag clean and closes it. Idempotent.
  Status Close();
  int64_t messages() const { return messages_; }
  // Payload bytes before and after compression, over all rows.
  int64_t payload_bytes() const { return payload_bytes_; }
  int64_t stored_bytes() const { return stored_bytes_; }
  int parts() const { return part_ + 1; }

 private:
  struct Db;
  BagWriter() = default;
  Status OpenPart();
  Status ClosePart(bool clean);
  Status Commit();
  std::string path_;
  BagOptions options_;
  std::vector<BagTopic> topics_;
  std::map<std::string, int> topic_ids_;
  std::map<std::string, std::string> metadata_;
  std::unique_ptr<Db> db_;
  int part_ = -1;
  int64_t messages_ = 0, payload_bytes_ = 0, stored_bytes_ = 0;
  int64_t part_rows_ = 0;  // rows since the last commit
  int64_t last_commit_ns_ = 0;
  // Compression so far per topic id (options_.compress_max_ratio).
  struct CompressionTally {
    int64_t tried = 0, in = 0, out = 0;  // the current window
    int64_t skipped = 0;                 // payloads stored while off
    bool off = false;
  };
  std::map<int, CompressionTally> tallies_;
  void* cctx_ = nullptr;  // ZSTD_CCtx, reused
  std::string scratch_;
  bool closed_ = false;
};

// What a read met besides good rows.
struct BagReadStats {
  int64_t rows = 0;      // good rows visited
  int64_t bad_rows = 0;  // rows counted and skipped
  int64_t missing = 0;   // rows the metadata promised that were not found
  std::vector<std::string> problems;  // one line per kind of damage
};

class BagReader {
 public:
  // Opens a bag file or a directory of parts. A file that is not a bag
  // (not SQLite, or no `format = gamatr-bag` row) is InvalidArgument naming
  // what is missing.
  static Status Open(const std::string& path, std::unique_ptr<BagReader>* out);
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;
  // The topics of all parts, and the metadata of the last part.
  const std::vector<BagTopic>& topics() const { return topics_; }
  const std::map<std::string, std::string>& metadata() const {
    return metadata_;
  }
  const std::vector<std::string>& files() const { return files_; }
  // Calls `visit` for every readable row, in recorded order, of the topics
  // in `only` (empty: all); stops early when visit returns false. Bad rows
  // and damage are counted in *stats, not returned as errors.
  Status ForEach(const std::vector<std::string>& only,
                 const std::function<bool(const BagMessage&)>& visit,
                 BagReadStats* stats);

 private:
  BagReader() = default;
  std::vector<std::string> files_;
  std::vector<BagTopic> topics_;
  std::map<std::string, std::string> metadata_;
};

}  // namespace gamatr::bus

#endif  // GAMATR_BUS_BAG_H_
