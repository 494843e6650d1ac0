#include "bus/bag.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <sqlite3.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>

#include "common/clock.h"
#include "common/sqlite_stmt.h"

namespace gamatr::bus {
namespace fs = std::filesystem;

namespace {

constexpr const char* kSchemaSql = R"sql(
CREATE TABLE metadata(key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL,
                    qos TEXT, schema TEXT, schema_version INTEGER,
                    descriptor BLOB);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                      recv_ns INTEGER NOT NULL, source_ns INTEGER,
                      writer INTEGER, key TEXT, state INTEGER NOT NULL,
                      schema TEXT, version INTEGER, hash INTEGER,
                      size INTEGER NOT NULL, codec INTEGER NOT NULL,
                      data BLOB);
)sql";

// Metadata keys the writer owns.
const std::set<std::string>& ReservedKeys() {
  static const std::set<std::string> k = {
      "format", "format_version", "part",       "messages",
      "clean",  "ended_ns",       "compression"};
  return k;
}

using Statement = SqliteStmt;

Status SqlError(sqlite3* db, const std::string& what) {
  return Status::IoError(what + ": " + (db ? sqlite3_errmsg(db) : "no db"));
}

Status Exec(sqlite3* db, const char* sql, const std::string& what) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    Status s = Status::IoError(what + ": " + (err ? err : "?"));
    sqlite3_free(err);
    return s;
  }
  return Status::Ok();
}

Status Prepare(sqlite3* db, const char* sql, Statement* st,
               const std::string& what) {
  if (sqlite3_prepare_v2(db, sql, -1, &st->s, nullptr) != SQLITE_OK)
    return SqlError(db, what);
  return Status::Ok();
}

void BindText(sqlite3_stmt* s, int i, const std::string& v) {
  sqlite3_bind_text(s, i, v.data(), static_cast<int>(v.size()),
                    SQLITE_TRANSIENT);
}

std::string ColumnText(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t ? std::string(reinterpret_cast<const char*>(t),
                         sqlite3_column_bytes(s, i))
           : std::string();
}

std::string ColumnBlob(sqlite3_stmt* s, int i) {
  const void* b = sqlite3_column_blob(s, i);
  return b ? std::string(static_cast<const char*>(b),
                         sqlite3_column_bytes(s, i))
           : std::string();
}

int StateCode(InstanceState s) {
  switch (s) {
    case InstanceState::kAlive:
      return 0;
    case InstanceState::kDisposed:
      return 1;
    case InstanceState::kNoWriters:
      return 2;
  }
  return 0;
}

std::string PartName(int part) {
  char b[32];
  std::snprintf(b, sizeof b, "%04d.db3", part);
  return b;
}

// Adds `file` and its dependencies to `set`, dependencies first.
void AddFile(const google::protobuf::FileDescriptor* file,
             std::set<std::string>* seen,
             google::protobuf::FileDescriptorSet* set) {
  if (!seen->insert(file->name()).second) return;
  for (int i = 0; i < file->dependency_count(); ++i)
    AddFile(file->dependency(i), seen, set);
  file->CopyTo(set->add_file());
}

}  // namespace

Status BagOptions::Validate() const {
  if (zstd_level < 0 || zstd_level > 19)
    return Status::InvalidArgument("zstd_level: must be in 0..19 (got " +
                                   std::to_string(zstd_level) + ")");
  if (compress_min_bytes < 0)
    return Status::InvalidArgument("compress_min_bytes: must be >= 0");
  if (compress_probe < 1)
    return Status::InvalidArgument("compress_probe: must be >= 1");
  if (compress_retry < 1)
    return Status::InvalidArgument("compress_retry: must be >= 1");
  if (!(compress_max_ratio > 0 && compress_max_ratio <= 1))
    return Status::InvalidArgument("compress_max_ratio: must be in (0, 1]");
  if (max_bytes != 0 && max_bytes < (int64_t{1} << 20))
    return Status::InvalidArgument(
        "max_bytes: must be 0 (one file) or >= 1 MiB (got " +
        std::to_string(max_bytes) + ")");
  if (commit_rows < 1)
    return Status::InvalidArgument("commit_rows: must be >= 1");
  if (!(commit_interval_s > 0))
    return Status::InvalidArgument("commit_interval_s: must be > 0");
  return Status::Ok();
}

Status TopicForBag(const std::string& topic, BagTopic* out) {
  const TopicInfo* info = FindTopic(topic);
  if (!info) return Status::InvalidArgument("topic: unknown '" + topic + "'");
  out->name = info->name;
  out->qos = QosClassName(info->qos);
  out->schema = info->schema();
  out->schema_version = kSchemaVersion;
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> seen;
  AddFile(info->prototype->GetDescriptor()->file(), &seen, &set);
  out->descriptor = set.SerializeAsString();
  return Status::Ok();
}

// ---- writer -------------------------------------------------------------

struct BagWriter::Db {
  sqlite3* db = nullptr;
  Statement insert, set_meta;
  std::string file;
  int64_t stored = 0;  // bytes of payload and row overhead in this part
  int64_t rows = 0;    // rows written to this part
  ~Db() {
    sqlite3_finalize(insert.s);
    insert.s = nullptr;
    sqlite3_finalize(set_meta.s);
    set_meta.s = nullptr;
    if (db) sqlite3_close(db);
  }
};

Status BagWriter::Create(const std::string& path, const BagOptions& options,
                         const std::vector<BagTopic>& topics,
                         const std::map<std::string, std::string>& metadata,
                         std::unique_ptr<BagWriter>* out) {
  GAMATR_RETURN_IF_ERROR(options.Validate());
  if (path.empty()) return Status::InvalidArgument("bag: empty path");
  std::error_code ec;
  if (fs::exists(path, ec))
    return Status::InvalidArgument("bag: " + path + " exists already");
  for (const auto& [k, v] : metadata) {
    if (ReservedKeys().count(k))
      return Status::InvalidArgument("metadata: '" + k + "' is reserved");
  }
  std::unique_ptr<BagWriter> w(new BagWriter());
  w->path_ = path;
  w->options_ = options;
  w->topics_ = topics;
  for (size_t i = 0; i < topics.size(); ++i) {
    if (!w->topic_ids_.emplace(topics[i].name, static_cast<int>(i) + 1).second)
      return Status::InvalidArgument("topics: '" + topics[i].name +
                                     "' given twice");
  }
  w->metadata_ = metadata;
  w->metadata_["compression"] =
      options.zstd_level > 0 ? "zstd-" + std::to_string(options.zstd_level)
                             : "none";
  if (options.max_bytes > 0 && !fs::create_directories(path, ec))
    return Status::IoError("bag: cannot create directory " + path + ": " +
                           ec.message());
  GAMATR_RETURN_IF_ERROR(w->OpenPart());
  *out = std::move(w);
  return Status::Ok();
}

BagWriter::~BagWriter() {
  if (!closed_ && db_) ClosePart(false);
  ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(cctx_));
}

Status BagWriter::OpenPart() {
  ++part_;
  auto d = std::make_unique<Db>();
  d->file = options_.max_bytes > 0
                ? (fs::path(path_) / PartName(part_)).string()
                : path_;
  if (sqlite3_open_v2(d->file.c_str(), &d->db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE,
                      nullptr) != SQLITE_OK)
    return SqlError(d->db, "bag: open " + d->file);
  const std::string what = "bag: " + d->file;
  GAMATR_RETURN_IF_ERROR(
      Exec(d->db, "PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;", what));
  GAMATR_RETURN_IF_ERROR(Exec(d->db, "BEGIN", what));
  GAMATR_RETURN_IF_ERROR(Exec(d->db, kSchemaSql, what));
  {
    Statement t;
    GAMATR_RETURN_IF_ERROR(
        Prepare(d->db,
                "INSERT INTO topics(id, name, qos, schema, schema_version, "
                "descriptor) VALUES(?,?,?,?,?,?)",
                &t, what));
    for (size_t i = 0; i < topics_.size(); ++i) {
      const BagTopic& bt = topics_[i];
      sqlite3_reset(t.s);
      sqlite3_bind_int(t.s, 1, static_cast<int>(i) + 1);
      BindText(t.s, 2, bt.name);
      BindText(t.s, 3, bt.qos);
      BindText(t.s, 4, bt.schema);
      sqlite3_bind_int64(t.s, 5, bt.schema_version);
      sqlite3_bind_blob(t.s, 6, bt.descriptor.data(),
                        static_cast<int>(bt.descriptor.size()),
                        SQLITE_TRANSIENT);
      if (sqlite3_step(t.s) != SQLITE_DONE)
        return SqlError(d->db, what + ": topic " + bt.name);
    }
  }
  GAMATR_RETURN_IF_ERROR(
      Prepare(d->db, "INSERT OR REPLACE INTO metadata(key, value) VALUES(?, ?)",
              &d->set_meta, what));
  GAMATR_RETURN_IF_ERROR(
      Prepare(d->db,
              "INSERT INTO messages(topic_id, recv_ns, source_ns, writer, key, "
              "state, schema, version, hash, size, codec, data) "
              "VALUES(?,?,?,?,?,?,?,?,?,?,?,?)",
              &d->insert, what));
  db_ = std::move(d);
  std::map<std::string, std::string> rows = metadata_;
  rows["format"] = kBagFormat;
  rows["format_version"] = std::to_string(kBagFormatVersion);
  rows["part"] = std::to_string(part_);
  rows["messages"] = "0";
  rows["clean"] = "0";
  for (const auto& [k, v] : rows) {
    sqlite3_reset(db_->set_meta.s);
    BindText(db_->set_meta.s, 1, k);
    BindText(db_->set_meta.s, 2, v);
    if (sqlite3_step(db_->set_meta.s) != SQLITE_DONE)
      return SqlError(db_->db, what + ": metadata " + k);
  }
  part_rows_ = 0;
  last_commit_ns_ = MonotonicNanos();
  return Commit();
}

Status BagWriter::SetMetadata(const std::string& key,
                              const std::string& value) {
  if (ReservedKeys().count(key))
    return Status::InvalidArgument("metadata: '" + key + "' is reserved");
  if (closed_) return Status::FailedPrecondition("bag: closed");
  metadata_[key] = value;
  sqlite3_reset(db_->set_meta.s);
  BindText(db_->set_meta.s, 1, key);
  BindText(db_->set_meta.s, 2, value);
  if (sqlite3_step(db_->set_meta.s) != SQLITE_DONE)
    return SqlError(db_->db, "bag: metadata " + key);
  return Status::Ok();
}

// Commits the rows written since the last commit together with the
// part's row count, and opens the next transaction.
Status BagWriter::Commit() {
  sqlite3_reset(db_->set_meta.s);
  BindText(db_->set_meta.s, 1, "messages");
  BindText(db_->set_meta.s, 2, std::to_string(db_->rows));
  if (sqlite3_step(db_->set_meta.s) != SQLITE_DONE)
    return SqlError(db_->db, "bag: metadata messages");
  GAMATR_RETURN_IF_ERROR(Exec(db_->db, "COMMIT; BEGIN", "bag: commit"));
  part_rows_ = 0;
  last_commit_ns_ = MonotonicNanos();
  return Status::Ok();
}

Status BagWriter::Flush() {
  if (closed_) return Status::FailedPrecondition("bag: closed");
  return Commit();
}

Status BagWriter::Write(const BagMessage& m) {
  if (closed_) return Status::FailedPrecondition("bag: closed");
  auto it = topic_ids_.find(m.topic);
  if (it == topic_ids_.end())
    return Status::InvalidArgument("topic: '" + m.topic +
                                   "' is not a topic of this bag");
  if (options_.max_bytes > 0 && db_->stored >= options_.max_bytes) {
    GAMATR_RETURN_IF_ERROR(ClosePart(true));
    GAMATR_RETURN_IF_ERROR(OpenPart());
  }
  const bool data = m.state == InstanceState::kAlive;
  const char* bytes = m.payload.data();
  size_t stored = m.payload.size();
  int codec = 0;
  CompressionTally& tally = tallies_[it->second];
  const bool eligible =
      data && options_.zstd_level > 0 &&
      m.payload.size() >= static_cast<size_t>(options_.compress_min_bytes);
  // A topic off compression is tried again after compress_retry payloads.
  if (eligible && tally.off && ++tally.skipped >= options_.compress_retry) {
    tally = CompressionTally{};
  }
  if (eligible && !tally.off) {
    if (!cctx_) cctx_ = ZSTD_createCCtx();
    scratch_.resize(ZSTD_compressBound(m.payload.size()));
    const size_t n = ZSTD_compressCCtx(
        static_cast<ZSTD_CCtx*>(cctx_), scratch_.data(), scratch_.size(),
        m.payload.data(), m.payload.size(), options_.zstd_level);
    if (!ZSTD_isError(n) && n < m.payload.size()) {
      bytes = scratch_.data();
      stored = n;
      codec = 1;
    }
    // Every compress_probe payloads: a topic whose payloads hardly shrank
    // is stored as it is for the next compress_retry ones.
    tally.in += static_cast<int64_t>(m.payload.size());
    tally.out += static_cast<int64_t>(stored);
    if (++tally.tried >= options_.compress_probe) {
      const bool off =
          static_cast<double>(tally.out) >
          options_.compress_max_ratio * static_cast<double>(tally.in);
      tally = CompressionTally{};
      tally.off = off;
    }
  }
  sqlite3_stmt* s = db_->insert.s;
  sqlite3_reset(s);
  sqlite3_bind_int(s, 1, it->second);
  sqlite3_bind_int64(s, 2, m.recv_ns);
  sqlite3_bind_int64(s, 3, m.source_ns);
  sqlite3_bind_int64(s, 4, static_cast<int64_t>(m.writer));
  BindText(s, 5, m.key);
  sqlite3_bind_int(s, 6, StateCode(m.state));
  BindText(s, 7, m.schema);
  sqlite3_bind_int64(s, 8, m.version);
  sqlite3_bind_int64(s, 9, static_cast<int64_t>(m.hash));
  sqlite3_bind_int64(s, 10, static_cast<int64_t>(m.payload.size()));
  sqlite3_bind_int(s, 11, codec);
  if (data)
    sqlite3_bind_blob(s, 12, bytes, static_cast<int>(stored), SQLITE_STATIC);
  else
    sqlite3_bind_null(s, 12);
  if (sqlite3_step(s) != SQLITE_DONE)
    return SqlError(db_->db, "bag: write " + m.topic);
  sqlite3_clear_bindings(s);
  ++messages_;
  ++part_rows_;
  ++db_->rows;
  payload_bytes_ += static_cast<int64_t>(m.payload.size());
  stored_bytes_ += static_cast<int64_t>(stored);
  db_->stored += static_cast<int64_t>(stored + m.key.size() + 64);
  if (part_rows_ >= options_.commit_rows ||
      MonotonicNanos() - last_commit_ns_ >
          static_cast<int64_t>(options_.commit_interval_s * 1e9))
    return Commit();
  return Status::Ok();
}

Status BagWriter::ClosePart(bool clean) {
  if (!db_) return Status::Ok();
  Status st = Status::Ok();
  if (clean) {
    const std::pair<const char*, std::string> rows[] = {
        {"clean", "1"}, {"ended_ns", std::to_string(WallNanos())}};
    for (const auto& [k, v] : rows) {
      sqlite3_reset(db_->set_meta.s);
      BindText(db_->set_meta.s, 1, k);
      BindText(db_->set_meta.s, 2, v);
      if (sqlite3_step(db_->set_meta.s) != SQLITE_DONE && st.ok())
        st = SqlError(db_->db, "bag: metadata " + std::string(k));
    }
  }
  Status c = Commit();
  if (st.ok()) st = c;
  Status e = Exec(db_->db, "COMMIT", "bag: commit");
  if (st.ok()) st = e;
  if (clean) Exec(db_->db, "PRAGMA wal_checkpoint(TRUNCATE)", "bag").ok();
  db_.reset();
  return st;
}

Status BagWriter::Close() {
  if (closed_) return Status::Ok();
  closed_ = true;
  return ClosePart(true);
}

// ---- reader -------------------------------------------------------------

namespace {

struct ReadDb {
  sqlite3* db = nullptr;
  ~ReadDb() {
    if (db) sqlite3_close(db);
  }
};

// Opens `file` and checks that it is a bag; fills its metadata.
Status OpenBagFile(const std::string& file, ReadDb* d,
                   std::map<std::string, std::string>* meta) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    return Status::NotFound(file + ": no such bag file");
  if (sqlite3_open_v2(file.c_str(), &d->db, SQLITE_OPEN_READWRITE, nullptr) !=
      SQLITE_OK) {
    sqlite3_close(d->db);
    d->db = nullptr;
    if (sqlite3_open_v2(file.c_str(), &d->db, SQLITE_OPEN_READONLY, nullptr) !=
        SQLITE_OK)
      return Status::InvalidArgument(file +
                                     ": cannot open: " + sqlite3_errmsg(d->db));
  }
  // A file cut short (its header counts more pages than it has) opens only
  // with the schema writable; this connection never writes the schema.
  sqlite3_exec(d->db, "PRAGMA writable_schema=ON", nullptr, nullptr, nullptr);
  Statement st;
  if (sqlite3_prepare_v2(d->db, "SELECT key, value FROM metadata", -1, &st.s,
                         nullptr) != SQLITE_OK) {
    const std::string e = sqlite3_errmsg(d->db);
    if (sqlite3_errcode(d->db) == SQLITE_NOTADB)
      return Status::InvalidArgument(file + ": not a bag (not an SQLite file)");
    return Status::InvalidArgument(
        file + ": not a bag (no metadata table: " + e + ")");
  }
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW)
    (*meta)[ColumnText(st.s, 0)] = ColumnText(st.s, 1);
  if (rc != SQLITE_DONE)
    return Status::InvalidArgument(
        file + ": metadata unreadable: " + sqlite3_errmsg(d->db));
  auto f = meta->find("format");
  if (f == meta->end() || f->second != kBagFormat)
    return Status::InvalidArgument(file +
                                   ": not a bag (metadata has no "
                                   "format = gamatr-bag row)");
  auto v = meta->find("format_version");
  const int version = v == meta->end() ? 0 : std::atoi(v->second.c_str());
  if (version < 1 || version > kBagFormatVersion)
    return Status::InvalidArgument(file + ": format_version " +
                                   (v == meta->end() ? "missing" : v->second) +
                                   " (this build reads 1.." +
                                   std::to_string(kBagFormatVersion) + ")");
  return Status::Ok();
}

Status ReadTopics(const std::string& file, sqlite3* db,
                  std::map<int, BagTopic>* out) {
  Statement st;
  if (sqlite3_prepare_v2(db,
                         "SELECT id, name, qos, schema, schema_version, "
                         "descriptor FROM topics",
                         -1, &st.s, nullptr) != SQLITE_OK)
    return Status::InvalidArgument(file +
                                   ": topics table: " + sqlite3_errmsg(db));
  int rc;
  while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
    BagTopic t;
    t.name = ColumnText(st.s, 1);
    t.qos = ColumnText(st.s, 2);
    t.schema = ColumnText(st.s, 3);
    t.schema_version = static_cast<uint32_t>(sqlite3_column_int64(st.s, 4));
    t.descriptor = ColumnBlob(st.s, 5);
    (*out)[sqlite3_column_int(st.s, 0)] = std::move(t);
  }
  if (rc != SQLITE_DONE)
    return Status::InvalidArgument(
        file + ": topics unreadable: " + sqlite3_errmsg(db));
  return Status::Ok();
}

}  // namespace

BagReader::~BagReader() = default;

Status BagReader::Open(const std::string& path,
                       std::unique_ptr<BagReader>* out) {
  std::unique_ptr<BagReader> r(new BagReader());
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec))
      if (e.path().extension() == ".db3") r->files_.push_back(e.path());
    std::sort(r->files_.begin(), r->files_.end());
    if (r->files_.empty())
      return Status::InvalidArgument(path +
                                     ": not a bag (a directory with "
                                     "no .db3 part files)");
  } else if (fs::exists(path, ec)) {
    r->files_.push_back(path);
  } else {
    return Status::NotFound(path + ": no such bag");
  }
  std::set<std::string> names;
  for (const std::string& file : r->files_) {
    ReadDb d;
    std::map<std::string, std::string> meta;
    GAMATR_RETURN_IF_ERROR(OpenBagFile(file, &d, &meta));
    std::map<int, BagTopic> topics;
    GAMATR_RETURN_IF_ERROR(ReadTopics(file, d.db, &topics));
    for (auto& [id, t] : topics)
      if (names.insert(t.name).second) r->topics_.push_back(t);
    r->metadata_ = std::move(meta);
  }
  *out = std::move(r);
  return Status::Ok();
}

Status BagReader::ForEach(const std::vector<std::string>& only,
                          const std::function<bool(const BagMessage&)>& visit,
                          BagReadStats* stats) {
  const std::set<std::string> wanted(only.begin(), only.end());
  std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(),
                                                          ZSTD_freeDCtx);
  std::string buffer;
  for (const std::string& file : files_) {
    ReadDb d;
    std::map<std::string, std::string> meta;
    GAMATR_RETURN_IF_ERROR(OpenBagFile(file, &d, &meta));
    std::map<int, BagTopic> topics;
    GAMATR_RETURN_IF_ERROR(ReadTopics(file, d.db, &topics));
    const int64_t promised = std::atoll(meta["messages"].c_str());
    Statement st;
    if (sqlite3_prepare_v2(
            d.db,
            "SELECT id, topic_id, recv_ns, source_ns, writer, key, state, "
            "schema, version, hash, size, codec, data FROM messages "
            "WHERE id > ? ORDER BY id LIMIT 4096",
            -1, &st.s, nullptr) != SQLITE_OK)
      return Status::InvalidArgument(
          file + ": messages table: " + sqlite3_errmsg(d.db));
    int64_t last = 0, seen = 0, skipped_probes = 0;
    bool more = true;
    while (more) {
      sqlite3_reset(st.s);
      sqlite3_bind_int64(st.s, 1, last);
      int64_t batch = 0;
      int rc;
      while ((rc = sqlite3_step(st.s)) == SQLITE_ROW) {
        ++batch;
        ++seen;
        last = sqlite3_column_int64(st.s, 0);
        auto t = topics.find(sqlite3_column_int(st.s, 1));
        const int state = sqlite3_column_int(st.s, 6);
        const int codec = sqlite3_column_int(st.s, 11);
        const int64_t size = sqlite3_column_int64(st.s, 10);
        if (t == topics.end() || state < 0 || state > 2 || size < 0 ||
            (codec != 0 && codec != 1)) {
          ++stats->bad_rows;
          continue;
        }
        if (!wanted.empty() && !wanted.count(t->second.name)) continue;
        BagMessage m;
        m.topic = t->second.name;
        m.recv_ns = sqlite3_column_int64(st.s, 2);
        m.source_ns = sqlite3_column_int64(st.s, 3);
        m.writer = static_cast<uint64_t>(sqlite3_column_int64(st.s, 4));
        m.key = ColumnText(st.s, 5);
        m.state = state == 0   ? InstanceState::kAlive
                  : state == 1 ? InstanceState::kDisposed
                               : InstanceState::kNoWriters;
        m.schema = ColumnText(st.s, 7);
        m.version = static_cast<uint32_t>(sqlite3_column_int64(st.s, 8));
        m.hash = static_cast<uint64_t>(sqlite3_column_int64(st.s, 9));
        const void* blob = sqlite3_column_blob(st.s, 12);
        const size_t n = static_cast<size_t>(sqlite3_column_bytes(st.s, 12));
        m.stored_bytes = static_cast<int64_t>(n);
        bool ok = true;
        if (codec == 0) {
          ok = n == static_cast<size_t>(size);
          if (ok && n) m.payload.assign(static_cast<const char*>(blob), n);
        } else {
          ok = blob != nullptr && ZSTD_getFrameContentSize(blob, n) ==
                                      static_cast<unsigned long long>(size);
          if (ok) {
            m.payload.resize(static_cast<size_t>(size));
            const size_t got = ZSTD_decompressDCtx(dctx.get(), m.payload.data(),
                                                   m.payload.size(), blob, n);
            ok = !ZSTD_isError(got) && got == static_cast<size_t>(size);
          }
        }
        if (!ok) {
          ++stats->bad_rows;
          continue;
        }
        ++stats->rows;
        if (!visit(m)) return Status::Ok();
      }
      if (rc == SQLITE_DONE) {
        more = batch == 4096;
        continue;
      }
      // A damaged page: say where (once per damaged span), then look for
      // readable rows after it, a row id at a time.
      if (batch > 0 || skipped_probes == 0)
        stats->problems.push_back(file + ": unreadable after row " +
                                  std::to_string(last) + ": " +
                                  sqlite3_errmsg(d.db));
      constexpr int kProbes = 64;
      if (batch > 0) skipped_probes = 0;
      if (++skipped_probes > kProbes) break;
      last += 1;
    }
    if (promised > seen) stats->missing += promised - seen;
  }
  return Status::Ok();
}

}  // namespace gamatr::bus
