#include "bus/bag.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace gamatr::bus {
namespace {
namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("gamatr_bag_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove_all(p);
  return p.string();
}

std::vector<BagTopic> Topics(const std::vector<std::string>& names) {
  std::vector<BagTopic> out;
  for (const auto& n : names) {
    BagTopic t;
    EXPECT_TRUE(TopicForBag(n, &t).ok()) << n;
    out.push_back(t);
  }
  return out;
}

// A deterministic sample: compressible text of `size` bytes, or random.
BagMessage Message(const std::string& topic, int i, size_t size, bool random) {
  BagMessage m;
  m.topic = topic;
  m.recv_ns = 1000000000LL + i * 1000LL;
  m.source_ns = 999000000LL + i;
  m.writer = 17 + static_cast<uint64_t>(i % 3);
  m.key = "k" + std::to_string(i % 5);
  m.schema = "gamatr.msg.Metric";
  m.version = 2;
  m.hash = 0xfedcba9876543210ULL + static_cast<uint64_t>(i);
  std::mt19937 rng(static_cast<uint32_t>(i));
  for (size_t j = 0; j < size; ++j)
    m.payload.push_back(random ? static_cast<char>(rng())
                               : static_cast<char>('a' + (j / 7) % 3));
  return m;
}

void ExpectSame(const BagMessage& a, const BagMessage& b) {
  EXPECT_EQ(a.topic, b.topic);
  EXPECT_EQ(a.recv_ns, b.recv_ns);
  EXPECT_EQ(a.source_ns, b.source_ns);
  EXPECT_EQ(a.writer, b.writer);
  EXPECT_EQ(a.key, b.key);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.schema, b.schema);
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(a.payload, b.payload);
}

std::vector<BagMessage> ReadAll(const std::string& path, BagReadStats* st,
                                const std::vector<std::string>& only = {}) {
  std::unique_ptr<BagReader> r;
  Status s = BagReader::Open(path, &r);
  EXPECT_TRUE(s.ok()) << s.ToString();
  std::vector<BagMessage> got;
  if (!r) return got;
  s = r->ForEach(
      only,
      [&](const BagMessage& m) {
        got.push_back(m);
        return true;
      },
      st);
  EXPECT_TRUE(s.ok()) << s.ToString();
  return got;
}

// Writes `want` into a new bag at `path`.
void WriteBag(const std::string& path, const BagOptions& o,
              const std::vector<BagMessage>& want) {
  std::unique_ptr<BagWriter> w;
  ASSERT_TRUE(BagWriter::Create(path, o, Topics({"metrics", "trajectory"}),
                                {{"scenario", "paper-2x8"}}, &w)
                  .ok());
  for (const auto& m : want) ASSERT_TRUE(w->Write(m).ok());
  ASSERT_TRUE(w->Close().ok());
}

// Writes `want` in a child process that then dies as a killed recorder
// would: committed, never closed.
void WriteBagAndDie(const std::string& path,
                    const std::vector<BagMessage>& want) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::unique_ptr<BagWriter> w;
    bool ok = BagWriter::Create(path, BagOptions{},
                                Topics({"metrics", "trajectory"}), {}, &w)
                  .ok();
    for (const auto& m : want) ok = ok && w->Write(m).ok();
    ok = ok && w->Flush().ok();
    ::_exit(ok ? 0 : 1);  // no destructor, no close
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST(BagTest, RoundTripsEveryFieldWithAndWithoutZstd) {
  for (int level : {0, 3}) {
    const std::string path = TempPath("rt" + std::to_string(level) + ".bag");
    std::vector<BagMessage> want;
    for (int i = 0; i < 300; ++i)
      want.push_back(Message(i % 2 ? "metrics" : "trajectory", i,
                             static_cast<size_t>(i * 13 % 2000), i % 3 == 0));
    BagMessage gone = Message("metrics", 300, 0, false);
    gone.state = InstanceState::kDisposed;
    gone.schema.clear();
    gone.version = 0;
    gone.hash = 0;
    want.push_back(gone);
    BagOptions o;
    o.zstd_level = level;
    std::unique_ptr<BagWriter> w;
    ASSERT_TRUE(BagWriter::Create(path, o, Topics({"metrics", "trajectory"}),
                                  {{"scenario", "paper-2x8"}}, &w)
                    .ok());
    for (const auto& m : want) ASSERT_TRUE(w->Write(m).ok());
    if (level > 0)
      EXPECT_LT(w->stored_bytes(), w->payload_bytes());
    else
      EXPECT_EQ(w->stored_bytes(), w->payload_bytes());
    ASSERT_TRUE(w->Close().ok());
    BagReadStats st;
    const auto got = ReadAll(path, &st);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], want[i]);
    EXPECT_EQ(st.rows, static_cast<int64_t>(want.size()));
    EXPECT_EQ(st.bad_rows, 0);
    EXPECT_EQ(st.missing, 0);
    std::unique_ptr<BagReader> r;
    ASSERT_TRUE(BagReader::Open(path, &r).ok());
    EXPECT_EQ(r->metadata().at("scenario"), "paper-2x8");
    EXPECT_EQ(r->metadata().at("clean"), "1");
    EXPECT_EQ(r->metadata().at("messages"), std::to_string(want.size()));
    ASSERT_EQ(r->topics().size(), 2u);
    EXPECT_EQ(r->topics()[0].name, "metrics");
    EXPECT_EQ(r->topics()[0].qos, "metrics");
    EXPECT_EQ(r->topics()[0].schema, "gamatr.msg.Metric");
    EXPECT_FALSE(r->topics()[0].descriptor.empty());
  }
}

TEST(BagTest, ATopicThatHardlyCompressesIsStoredAsItIs) {
  const std::string path = TempPath("ratio.bag");
  BagOptions o;
  o.zstd_level = 1;
  std::vector<BagMessage> want;
  o.compress_retry = 10;
  for (int i = 0; i < 60; ++i) {
    // trajectory: compressible; metrics: 95 % random bytes (about 0.95).
    BagMessage m = Message(i % 2 ? "metrics" : "trajectory", i, 4000, i % 2);
    if (i % 2) std::fill(m.payload.begin(), m.payload.begin() + 200, '\0');
    want.push_back(m);
  }
  WriteBag(path, o, want);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  auto count = [&](const char* sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &st, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(st), SQLITE_ROW);
    const int n = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    return n;
  };
  // Of the 30 metrics payloads (about 0.95 each), the first 16 were
  // compressed, the next 9 stored as they are, and from the 10th payload
  // off compression on (the 26th) compressed again; every trajectory
  // payload is compressed.
  EXPECT_EQ(count("SELECT sum(codec) FROM messages m JOIN topics t ON "
                  "t.id = m.topic_id WHERE t.name = 'metrics'"),
            21);
  EXPECT_EQ(count("SELECT sum(codec) FROM messages m JOIN topics t ON "
                  "t.id = m.topic_id WHERE t.name = 'trajectory'"),
            30);
  sqlite3_close(db);
  BagReadStats st;
  const auto got = ReadAll(path, &st);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], want[i]);
}

TEST(BagTest, ReadsOnlyTheTopicsAsked) {
  const std::string path = TempPath("only.bag");
  std::vector<BagMessage> want;
  for (int i = 0; i < 40; ++i)
    want.push_back(Message(i % 4 ? "metrics" : "trajectory", i, 100, false));
  WriteBag(path, BagOptions{}, want);
  BagReadStats st;
  const auto got = ReadAll(path, &st, {"trajectory"});
  ASSERT_EQ(got.size(), 10u);
  for (const auto& m : got) EXPECT_EQ(m.topic, "trajectory");
}

TEST(BagTest, SplitsIntoPartsReadAsOneBag) {
  const std::string path = TempPath("split.bag");
  BagOptions o;
  o.max_bytes = 1 << 20;
  std::vector<BagMessage> want;
  for (int i = 0; i < 120; ++i)
    want.push_back(Message("trajectory", i, 40000, true));
  WriteBag(path, o, want);
  std::unique_ptr<BagReader> r;
  ASSERT_TRUE(BagReader::Open(path, &r).ok());
  EXPECT_GE(r->files().size(), 4u);
  BagReadStats st;
  const auto got = ReadAll(path, &st);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], want[i]);
  for (const auto& f : r->files()) EXPECT_LT(fs::file_size(f), 2u << 20) << f;
}

TEST(BagTest, AnUnclosedBagOpensWithItsCommittedRows) {
  const std::string path = TempPath("killed.bag");
  std::vector<BagMessage> want;
  for (int i = 0; i < 50; ++i) want.push_back(Message("metrics", i, 80, false));
  WriteBagAndDie(path, want);
  BagReadStats st;
  const auto got = ReadAll(path, &st);
  EXPECT_EQ(got.size(), want.size());
  EXPECT_EQ(st.missing, 0);
  std::unique_ptr<BagReader> r;
  ASSERT_TRUE(BagReader::Open(path, &r).ok());
  EXPECT_EQ(r->metadata().at("clean"), "0");
}

TEST(BagTest, GarbledRowsAreCountedAndSkipped) {
  const std::string path = TempPath("garbled.bag");
  std::vector<BagMessage> want;
  for (int i = 0; i < 100; ++i)
    want.push_back(Message("metrics", i, 500, false));
  BagOptions o;
  o.zstd_level = 1;
  WriteBag(path, o, want);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  // Rows 10-14: an unknown topic; 20-22: a payload that is not zstd;
  // 30: a size that does not match; 40: a bad state.
  const char* sql =
      "UPDATE messages SET topic_id = 99 WHERE id BETWEEN 10 AND 14;"
      "UPDATE messages SET data = x'00112233' WHERE id BETWEEN 20 AND 22;"
      "UPDATE messages SET size = 7 WHERE id = 30;"
      "UPDATE messages SET state = 9 WHERE id = 40;";
  ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  BagReadStats st;
  const auto got = ReadAll(path, &st);
  EXPECT_EQ(st.bad_rows, 10);
  EXPECT_EQ(st.rows, 90);
  EXPECT_EQ(got.size(), 90u);
  EXPECT_EQ(st.missing, 0);
}

TEST(BagTest, ATruncatedBagReportsWhatIsMissing) {
  const std::string path = TempPath("truncated.bag");
  std::vector<BagMessage> want;
  for (int i = 0; i < 400; ++i)
    want.push_back(Message("trajectory", i, 3000, true));
  WriteBag(path, BagOptions{}, want);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  std::unique_ptr<BagReader> r;
  const Status opened = BagReader::Open(path, &r);
  ASSERT_TRUE(opened.ok()) << opened.ToString();
  BagReadStats st;
  std::vector<BagMessage> got;
  ASSERT_TRUE(r->ForEach(
                   {},
                   [&](const BagMessage& m) {
                     got.push_back(m);
                     return true;
                   },
                   &st)
                  .ok());
  EXPECT_GT(got.size(), 0u);
  EXPECT_LT(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) ExpectSame(got[i], want[i]);
  EXPECT_EQ(st.rows + st.bad_rows + st.missing,
            static_cast<int64_t>(want.size()));
  EXPECT_FALSE(st.problems.empty());
}

TEST(BagTest, AFileThatIsNotABagIsRejectedByName) {
  const std::string text = TempPath("text.bag");
  std::ofstream(text) << "this is not a database, just some text\n";
  std::unique_ptr<BagReader> r;
  Status s = BagReader::Open(text, &r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a bag"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find(text), std::string::npos) << s.message();

  const std::string other = TempPath("other.db");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE t(x)", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  s = BagReader::Open(other, &r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no metadata table"), std::string::npos)
      << s.message();
  s = BagReader::Open(TempPath("absent.bag"), &r);
  EXPECT_EQ(s.code(), Status::Code::kNotFound) << s.ToString();
}

TEST(BagTest, BadOptionsAndInputNameTheField) {
  BagOptions o;
  o.zstd_level = 25;
  EXPECT_NE(o.Validate().message().find("zstd_level"), std::string::npos);
  o = BagOptions{};
  o.max_bytes = 1000;
  EXPECT_NE(o.Validate().message().find("max_bytes"), std::string::npos);
  std::unique_ptr<BagWriter> w;
  const std::string path = TempPath("bad.bag");
  EXPECT_NE(BagWriter::Create(path, BagOptions{}, Topics({"metrics"}),
                              {{"messages", "3"}}, &w)
                .message()
                .find("reserved"),
            std::string::npos);
  ASSERT_TRUE(
      BagWriter::Create(path, BagOptions{}, Topics({"metrics"}), {}, &w).ok());
  Status s = w->Write(Message("weights", 0, 10, false));
  EXPECT_NE(s.message().find("weights"), std::string::npos);
  ASSERT_TRUE(w->Close().ok());
  EXPECT_NE(BagWriter::Create(path, BagOptions{}, Topics({"metrics"}), {}, &w)
                .message()
                .find("exists"),
            std::string::npos);
  BagTopic t;
  EXPECT_NE(TopicForBag("nope", &t).message().find("nope"), std::string::npos);
}

}  // namespace
}  // namespace gamatr::bus
