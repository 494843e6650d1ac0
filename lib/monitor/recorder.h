// Recorder: every metric, episode and trace of a run into SQLite (WAL).
//
// Tables (idempotent keys, so a restarted monitor that is served the same
// transient-local history again inserts nothing twice):
//   runs(run PK, algo, scenario, seed, config, start_time)
//   metrics(run, source, name, step, labels, wall_time, value, uav,
//           histogram)
//           PK (run, source, name, step, labels); labels: the sorted
//           "key=value,..." text of the message's labels, uav: its uav
//           label as a number (NULL without one), histogram: a histogram
//           metric's {"counts": [...], "sum": s} (NULL for others)
//   episodes(run, worker, env, episode, agent, episode_reward, mean_rate,
//            fairness_std, gus_served) PK (run, worker, env, episode, agent)
//   traces(run, worker, agent, iteration, env, episode_reward, trace)
//          PK (run, worker, agent): the last episode of each worker, the
//          trace column holding the serialised msg::EpisodeTrace
// Each call is one transaction (RecordMetrics: the whole batch, a metric
// that fails rolled back alone); after SIGKILL the file is consistent.
// Thread safety: one thread per Recorder.
#ifndef GAMATR_MONITOR_RECORDER_H_
#define GAMATR_MONITOR_RECORDER_H_

#include <sqlite3.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/sqlite_stmt.h"
#include "common/status.h"
#include "gamatr.pb.h"

namespace gamatr::monitor {

// A prepared statement, finalised on destruction.
using Stmt = SqliteStmt;

class Recorder {
 public:
  Recorder() = default;
  // Owns the database connection: not copyable.
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  ~Recorder();
  static Status Open(const std::string& path, Recorder* out);
  Status RecordMetric(const msg::Metric& m);
  // All of `ms` in one transaction; returns the first failure (the others
  // are recorded).
  Status RecordMetrics(const std::vector<const msg::Metric*>& ms);
  // Per run, the receipt the monitor's Hello carries: the highest learner
  // iteration n such that the "iterations" metric of every iteration from
  // the run's first in the database up to n is committed (a gap left by a
  // learner that died with unrecorded metrics holds it back until the
  // restarted learner publishes them again).
  const std::map<std::string, int64_t>& recorded_iterations() const {
    return recorded_iterations_;
  }
  Status RecordTrace(const msg::EpisodeTrace& t);
  Status RecordRun(const std::string& run,
                   const std::map<std::string, std::string>& config);

  // Queries for the views and the report.
  struct CurvePoint {
    std::string run, algo, scenario;
    int uav = 0;
    int64_t step = 0;
    double value = 0;
    // The episodes the run had played by the end of the iteration (its
    // iteration_episodes summed up to it), or -1 if it recorded none.
    double episodes = -1;
  };
  // Learner mean episode reward per UAV and iteration, all runs.
  Status Curves(std::vector<CurvePoint>* out) const;
  struct EpisodeRow {
    std::string run, algo, scenario;
    int uav = 0;
    int64_t episode = 0;
    double reward = 0;
  };
  Status Episodes(std::vector<EpisodeRow>* out) const;
  Status Traces(std::vector<msg::EpisodeTrace>* out) const;
  // Rows in a table (tests).
  int64_t Count(const std::string& table) const;
  Status IntegrityCheck() const;

 private:
  Status Exec(const std::string& sql) const;
  // Prepares `sql` into `st`; the error names the statement.
  Status Prepare(const std::string& sql, Stmt* st) const;
  Status Migrate();
  // The inserts of one metric, inside RecordMetric's transaction.
  // One metric: its metrics row, its episodes cell (a sim's per-episode
  // metric), its runs row (the learner's).
  Status InsertMetric(const msg::Metric& m);
  Status InsertMetricRow(const msg::Metric& m, const std::string& run);
  Status InsertEpisodeCell(const msg::Metric& m, const std::string& run);
  Status InsertRunOf(const msg::Metric& m, const std::string& run);
  sqlite3* db_ = nullptr;
  std::map<std::string, std::string> algo_of_run_;
  std::map<std::string, int64_t> recorded_iterations_;
  std::map<std::string, std::set<int64_t>> iterations_seen_;  // per run
  Status LoadReceipts();
  void UpdateReceipt(const std::string& run);
};

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_RECORDER_H_
