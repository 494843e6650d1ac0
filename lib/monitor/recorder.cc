#include "monitor/recorder.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "bus/metrics.h"

namespace gamatr::monitor {

namespace {

// How long a statement waits for another connection's lock (a report
// reading the database while the monitor writes) before it fails.
constexpr int kBusyTimeoutMs = 5000;

std::string LabelsText(const msg::Metric& m) {
  // Sorted key=value pairs (protobuf maps are unordered).
  std::map<std::string, std::string> sorted(m.labels().begin(),
                                            m.labels().end());
  std::string out;
  for (const auto& [k, v] : sorted)
    out += (out.empty() ? "" : ",") + k + "=" + v;
  return out;
}

// {"counts":[...],"sum":x} of a histogram metric, "" without one.
std::string HistogramText(const msg::Metric& m) {
  if (!m.has_histogram()) return "";
  nlohmann::json j;
  j["counts"] = std::vector<uint64_t>(m.histogram().counts().begin(),
                                      m.histogram().counts().end());
  j["sum"] = m.histogram().sum();
  return j.dump();
}

using bus::metrics::Label;

// A label's value as an integer in [lo, hi]; false if it is not one whole.
bool LabelInt(const msg::Metric& m, const char* key, int64_t lo, int64_t hi,
              int64_t* out) {
  const std::string v = Label(m, key);
  const char* end = v.data() + v.size();
  auto [p, ec] = std::from_chars(v.data(), end, *out);
  return ec == std::errc() && p == end && !v.empty() && *out >= lo &&
         *out <= hi;
}
namespace mt = bus::metrics;
namespace lb = bus::metrics::label;

}  // namespace

Recorder::~Recorder() {
  if (db_) sqlite3_close(db_);
}

Status Recorder::Prepare(const std::string& sql, Stmt* st) const {
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st->s, nullptr) != SQLITE_OK) {
    return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_) +
                           " in: " + sql.substr(0, 60));
  }
  return Status::Ok();
}

Status Recorder::Exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    std::string e = err ? err : "?";
    sqlite3_free(err);
    return Status::IoError("sqlite: " + e);
  }
  return Status::Ok();
}

Status Recorder::Open(const std::string& path, Recorder* out) {
  if (out->db_) sqlite3_close(out->db_);
  out->db_ = nullptr;
  if (sqlite3_open(path.c_str(), &out->db_) != SQLITE_OK) {
    return Status::IoError(
        path + ": cannot open database: " + sqlite3_errmsg(out->db_));
  }
  if (sqlite3_busy_timeout(out->db_, kBusyTimeoutMs) != SQLITE_OK) {
    return Status::IoError(
        path + ": cannot set the busy timeout: " + sqlite3_errmsg(out->db_));
  }
  GAMATR_RETURN_IF_ERROR(
      out->Exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;"));
  GAMATR_RETURN_IF_ERROR(out->Exec(
      "CREATE TABLE IF NOT EXISTS runs(run TEXT PRIMARY KEY, algo TEXT, "
      "scenario TEXT, seed TEXT,"
      " config TEXT, start_time REAL);"
      "CREATE TABLE IF NOT EXISTS metrics(run TEXT, source TEXT, name TEXT, "
      "step INTEGER,"
      " labels TEXT, wall_time REAL, value REAL, uav INTEGER, histogram TEXT,"
      " PRIMARY KEY(run, source, name, step, labels));"
      "CREATE TABLE IF NOT EXISTS episodes(run TEXT, worker INTEGER, env "
      "INTEGER, episode INTEGER,"
      " agent INTEGER, episode_reward REAL, mean_rate REAL, fairness_std REAL, "
      "gus_served REAL,"
      " PRIMARY KEY(run, worker, env, episode, agent));"
      "CREATE TABLE IF NOT EXISTS traces(run TEXT, worker INTEGER, agent "
      "INTEGER, iteration INTEGER,"
      " env INTEGER, episode_reward REAL, trace BLOB, PRIMARY KEY(run, worker, "
      "agent));"));
  GAMATR_RETURN_IF_ERROR(out->Migrate());
  return out->LoadReceipts();
}

Status Recorder::LoadReceipts() {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(
      Prepare("SELECT DISTINCT run, CAST(value AS INTEGER) FROM metrics "
              "WHERE source = ? AND name = ?",
              &st));
  sqlite3_bind_text(st.s, 1, mt::kLearner, -1, SQLITE_STATIC);
  sqlite3_bind_text(st.s, 2, mt::kIterations, -1, SQLITE_STATIC);
  std::set<std::string> runs;
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    const char* run =
        reinterpret_cast<const char*>(sqlite3_column_text(st.s, 0));
    iterations_seen_[run ? run : ""].insert(sqlite3_column_int64(st.s, 1));
    runs.insert(run ? run : "");
  }
  for (const auto& run : runs) UpdateReceipt(run);
  return Status::Ok();
}

void Recorder::UpdateReceipt(const std::string& run) {
  const std::set<int64_t>& seen = iterations_seen_[run];
  if (seen.empty()) return;
  int64_t r = *seen.begin();
  for (auto it = std::next(seen.begin()); it != seen.end() && *it == r + 1;
       ++it)
    r = *it;
  recorded_iterations_[run] = r;
}

Status Recorder::Migrate() {
  // Databases written before a column: add it (uav: and fill it).
  auto has = [&](const char* column, bool* out) {
    Stmt st;
    GAMATR_RETURN_IF_ERROR(Prepare(
        std::string(
            "SELECT 1 FROM pragma_table_info('metrics') WHERE name = '") +
            column + "'",
        &st));
    *out = sqlite3_step(st.s) == SQLITE_ROW;
    return Status::Ok();
  };
  bool uav = false, histogram = false;
  GAMATR_RETURN_IF_ERROR(has("uav", &uav));
  if (!uav) {
    GAMATR_RETURN_IF_ERROR(Exec(
        "ALTER TABLE metrics ADD COLUMN uav INTEGER;"
        "UPDATE metrics SET uav = CAST(substr(labels, instr(labels, 'uav=') + "
        "4) AS INTEGER) WHERE instr(labels, 'uav=') > 0;"));
  }
  GAMATR_RETURN_IF_ERROR(has("histogram", &histogram));
  if (!histogram)
    GAMATR_RETURN_IF_ERROR(
        Exec("ALTER TABLE metrics ADD COLUMN histogram TEXT;"));
  return Status::Ok();
}

Status Recorder::RecordRun(const std::string& run,
                           const std::map<std::string, std::string>& cfg) {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(
      Prepare("INSERT OR IGNORE INTO runs(run, algo, scenario, seed, "
              "config, start_time)"
              " VALUES(?, ?, ?, ?, ?, julianday('now'))",
              &st));
  auto get = [&](const char* k) {
    auto it = cfg.find(k);
    return it == cfg.end() ? std::string() : it->second;
  };
  std::string all;
  for (const auto& [k, v] : cfg) all += k + "=" + v + "\n";
  std::string algo = get(lb::kAlgo), scenario = get(lb::kScenario),
              seed = get(lb::kSeed);
  sqlite3_bind_text(st.s, 1, run.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, algo.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 3, scenario.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 4, seed.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 5, all.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE)
    return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_));
  return Status::Ok();
}

Status Recorder::RecordMetric(const msg::Metric& m) {
  return RecordMetrics({&m});
}

Status Recorder::RecordMetrics(const std::vector<const msg::Metric*>& ms) {
  if (ms.empty()) return Status::Ok();
  GAMATR_RETURN_IF_ERROR(Exec("BEGIN"));
  Status first;
  std::map<std::string, std::vector<int64_t>> receipt;  // once committed
  for (const msg::Metric* m : ms) {
    Status s = Exec("SAVEPOINT metric");
    if (s.ok()) s = InsertMetric(*m);
    if (!s.ok()) {
      Exec("ROLLBACK TO metric");
      if (first.ok()) first = s;
    } else if (m->source() == mt::kLearner && m->name() == mt::kIterations) {
      receipt[Label(*m, lb::kRun)].push_back(
          static_cast<int64_t>(m->value()));  // iterations completed
    }
    Exec("RELEASE metric");
  }
  Status c = Exec("COMMIT");
  if (!c.ok()) {
    Exec("ROLLBACK");
    return c;
  }
  for (const auto& [run, its] : receipt) {
    iterations_seen_[run].insert(its.begin(), its.end());
    UpdateReceipt(run);
  }
  return first;
}

Status Recorder::InsertMetric(const msg::Metric& m) {
  const std::string run = Label(m, lb::kRun);
  GAMATR_RETURN_IF_ERROR(InsertMetricRow(m, run));
  GAMATR_RETURN_IF_ERROR(InsertEpisodeCell(m, run));
  return InsertRunOf(m, run);
}

Status Recorder::InsertMetricRow(const msg::Metric& m, const std::string& run) {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(
      Prepare("INSERT OR IGNORE INTO metrics(run, source, name, step, "
              "labels, wall_time, value, uav, histogram)"
              " VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?)",
              &st));
  const std::string labels = LabelsText(m);
  sqlite3_bind_text(st.s, 1, run.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 2, m.source().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st.s, 3, m.name().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.s, 4, m.step());
  sqlite3_bind_text(st.s, 5, labels.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st.s, 6, m.wall_time());
  sqlite3_bind_double(st.s, 7, m.value());
  int64_t uav = 0;
  if (LabelInt(m, lb::kUav, INT64_MIN, INT64_MAX, &uav))
    sqlite3_bind_int64(st.s, 8, uav);
  else
    sqlite3_bind_null(st.s, 8);
  const std::string hist = HistogramText(m);
  if (hist.empty())
    sqlite3_bind_null(st.s, 9);
  else
    sqlite3_bind_text(st.s, 9, hist.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE)
    return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_));
  return Status::Ok();
}

Status Recorder::InsertEpisodeCell(const msg::Metric& m,
                                   const std::string& run) {
  // Per-episode metrics of the sims also fill the episodes table.
  static const std::map<std::string, int> kEpisodeColumn = {
      {mt::kEpisodeReward, 5},
      {mt::kMeanRateMbps, 6},
      {mt::kFairnessStdMbps, 7},
      {mt::kGusServed, 8}};
  auto col = kEpisodeColumn.find(m.name());
  // Its cell: worker, env and uav (1-based) as integers; a metric without
  // them is in the metrics table only.
  constexpr int64_t kMaxIndex = 1 << 30;
  int64_t worker = 0, env = 0, uav = 0;
  if (col != kEpisodeColumn.end() && mt::IsSimSource(m.source()) &&
      LabelInt(m, lb::kWorker, 0, kMaxIndex, &worker) &&
      LabelInt(m, lb::kEnv, 0, kMaxIndex, &env) &&
      LabelInt(m, lb::kUav, 1, kMaxIndex, &uav)) {
    static const char* kCols[] = {"",          "",
                                  "",          "",
                                  "",          "episode_reward",
                                  "mean_rate", "fairness_std",
                                  "gus_served"};
    std::string sql =
        std::string("INSERT INTO episodes(run, worker, env, episode, agent, ") +
        kCols[col->second] +
        ") VALUES(?, ?, ?, ?, ?, ?) ON CONFLICT DO UPDATE SET " +
        kCols[col->second] + " = excluded." + kCols[col->second];
    Stmt st;
    GAMATR_RETURN_IF_ERROR(Prepare(sql.c_str(), &st));
    sqlite3_bind_text(st.s, 1, run.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st.s, 2, worker);
    sqlite3_bind_int64(st.s, 3, env);
    sqlite3_bind_int64(st.s, 4, m.step());
    sqlite3_bind_int64(st.s, 5, uav - 1);
    sqlite3_bind_double(st.s, 6, m.value());
    if (sqlite3_step(st.s) != SQLITE_DONE)
      return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_));
  }
  return Status::Ok();
}

Status Recorder::InsertRunOf(const msg::Metric& m, const std::string& run) {
  if (!run.empty() && m.source() == mt::kLearner) {
    if (m.name() == mt::kRunConfig) {
      // The full configuration replaces the summary an earlier metric made.
      std::map<std::string, std::string> cfg(m.labels().begin(),
                                             m.labels().end());
      Stmt st;
      GAMATR_RETURN_IF_ERROR(Prepare(
          "DELETE FROM runs WHERE run = ? AND config NOT LIKE '%train.%'",
          &st));
      sqlite3_bind_text(st.s, 1, run.c_str(), -1, SQLITE_TRANSIENT);
      if (sqlite3_step(st.s) != SQLITE_DONE)
        return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_));
      GAMATR_RETURN_IF_ERROR(RecordRun(run, cfg));
      algo_of_run_[run] = Label(m, lb::kAlgo);
    } else if (!algo_of_run_.count(run)) {
      algo_of_run_[run] = Label(m, lb::kAlgo);
      GAMATR_RETURN_IF_ERROR(
          RecordRun(run, {{lb::kAlgo, Label(m, lb::kAlgo)},
                          {lb::kScenario, Label(m, lb::kScenario)},
                          {lb::kSeed, Label(m, lb::kSeed)}}));
    }
  }
  return Status::Ok();
}

Status Recorder::RecordTrace(const msg::EpisodeTrace& t) {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(Prepare(
      "INSERT INTO traces(run, worker, agent, iteration, env, episode_reward, "
      "trace)"
      " VALUES(?, ?, ?, ?, ?, ?, ?) ON CONFLICT(run, worker, agent) DO UPDATE "
      "SET"
      " iteration = excluded.iteration, env = excluded.env,"
      " episode_reward = excluded.episode_reward, trace = excluded.trace"
      " WHERE excluded.iteration >= traces.iteration",
      &st));
  const std::string bytes = t.SerializeAsString();
  sqlite3_bind_text(st.s, 1, t.run().c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.s, 2, t.worker());
  sqlite3_bind_int64(st.s, 3, t.agent());
  sqlite3_bind_int64(st.s, 4, t.iteration());
  sqlite3_bind_int64(st.s, 5, t.env_id());
  sqlite3_bind_double(st.s, 6, t.episode_reward());
  sqlite3_bind_blob(st.s, 7, bytes.data(), static_cast<int>(bytes.size()),
                    SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE)
    return Status::IoError(std::string("sqlite: ") + sqlite3_errmsg(db_));
  return Status::Ok();
}

Status Recorder::Curves(std::vector<CurvePoint>* out) const {
  // run -> step -> episodes played by the end of that step.
  std::map<std::string, std::map<int64_t, double>> played;
  {
    Stmt ep;
    GAMATR_RETURN_IF_ERROR(
        Prepare("SELECT run, step, value FROM metrics WHERE source = ? AND "
                "name = ? ORDER BY run, step",
                &ep));
    sqlite3_bind_text(ep.s, 1, mt::kLearner, -1, SQLITE_STATIC);
    sqlite3_bind_text(ep.s, 2, mt::kIterationEpisodes, -1, SQLITE_STATIC);
    std::string last_run;
    double sum = 0;
    while (sqlite3_step(ep.s) == SQLITE_ROW) {
      const std::string run =
          reinterpret_cast<const char*>(sqlite3_column_text(ep.s, 0));
      if (run != last_run) sum = 0, last_run = run;
      sum += sqlite3_column_double(ep.s, 2);
      played[run][sqlite3_column_int64(ep.s, 1)] = sum;
    }
  }
  Stmt st;
  GAMATR_RETURN_IF_ERROR(
      Prepare("SELECT m.run, IFNULL(r.algo, ''), IFNULL(m.uav, 0), m.step, "
              "m.value, IFNULL(r.scenario, '') FROM "
              "metrics m"
              " LEFT JOIN runs r ON r.run = m.run"
              " WHERE m.source = 'learner' AND m.name = 'mean_episode_reward'"
              " ORDER BY m.run, m.uav, m.step",
              &st));
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    CurvePoint p;
    p.run = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 0));
    p.algo = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 1));
    p.uav = static_cast<int>(sqlite3_column_int64(st.s, 2));
    p.step = sqlite3_column_int64(st.s, 3);
    p.value = sqlite3_column_double(st.s, 4);
    p.scenario = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 5));
    const auto run = played.find(p.run);
    if (run != played.end()) {
      const auto at = run->second.find(p.step);
      if (at != run->second.end()) p.episodes = at->second;
    }
    out->push_back(p);
  }
  return Status::Ok();
}

Status Recorder::Episodes(std::vector<EpisodeRow>* out) const {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(Prepare(
      "SELECT e.run, IFNULL(r.algo, ''), e.agent, e.episode, e.episode_reward,"
      " IFNULL(r.scenario, '') FROM episodes e LEFT JOIN runs r ON r.run = "
      "e.run"
      " WHERE e.episode_reward IS NOT NULL ORDER BY e.run, e.agent, e.episode",
      &st));
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    EpisodeRow r;
    r.run = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 0));
    r.algo = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 1));
    r.uav = static_cast<int>(sqlite3_column_int64(st.s, 2)) + 1;
    r.episode = sqlite3_column_int64(st.s, 3);
    r.reward = sqlite3_column_double(st.s, 4);
    r.scenario = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 5));
    out->push_back(r);
  }
  return Status::Ok();
}

Status Recorder::Traces(std::vector<msg::EpisodeTrace>* out) const {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(
      Prepare("SELECT trace FROM traces ORDER BY run, worker, agent", &st));
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    msg::EpisodeTrace t;
    if (t.ParseFromArray(sqlite3_column_blob(st.s, 0),
                         sqlite3_column_bytes(st.s, 0))) {
      out->push_back(std::move(t));
    }
  }
  return Status::Ok();
}

int64_t Recorder::Count(const std::string& table) const {
  Stmt st;
  std::string sql = "SELECT COUNT(*) FROM " + table;
  if (!Prepare(sql, &st).ok()) return -1;
  return sqlite3_step(st.s) == SQLITE_ROW ? sqlite3_column_int64(st.s, 0) : -1;
}

Status Recorder::IntegrityCheck() const {
  Stmt st;
  GAMATR_RETURN_IF_ERROR(Prepare("PRAGMA integrity_check", &st));
  if (sqlite3_step(st.s) != SQLITE_ROW)
    return Status::IoError("integrity_check: no result");
  std::string r = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 0));
  return r == "ok" ? Status::Ok() : Status::IoError("integrity_check: " + r);
}

}  // namespace gamatr::monitor
