// Import of an experiment grid's records (gamatr-experiment run --out DIR)
// into a monitor database, so that the dashboard and the report show the
// grid's runs: DIR/runs/<scenario>/<algo>/s<seed>/train.csv, one row per
// iteration, columns `iteration` and `reward_uav<m>` (m = 1..M). Each row
// becomes the learner's mean_episode_reward of run <scenario>/<algo>/s<seed>
// (labels run, algo, scenario, seed, uav). A run's trace.csv (the last
// steps of an evaluation episode, gamatr-train --trace) becomes one
// EpisodeTrace per UAV of worker 0 at the run's last iteration, so the
// dashboard shows its trajectories; its episodes.csv (gamatr-train
// --episodes-csv) fills the episodes table, one row per training episode,
// env and UAV (the box plots). Runs without a train.csv (the built-in
// policies) are skipped. Importing again inserts nothing twice.
// Thread safety: as the Recorder.
#ifndef GAMATR_MONITOR_IMPORT_H_
#define GAMATR_MONITOR_IMPORT_H_

#include <string>

#include "common/status.h"
#include "monitor/recorder.h"

namespace gamatr::monitor {

struct ImportStats {
  int runs = 0;          // train.csv files read
  int64_t metrics = 0;   // mean_episode_reward samples recorded
  int traces = 0;        // trace.csv files read
  int64_t episodes = 0;  // episode rewards recorded (per env and UAV)
};

// Errors name the file, its line and the column.
Status ImportGrid(const std::string& grid_dir, Recorder* r, ImportStats* stats);

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_IMPORT_H_
