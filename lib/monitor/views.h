// The monitor's JSON API and the paper-style report, from a Recorder.
// Thread safety: as the Recorder.
#ifndef GAMATR_MONITOR_VIEWS_H_
#define GAMATR_MONITOR_VIEWS_H_

#include <string>

#include "common/status.h"
#include "monitor/recorder.h"

namespace gamatr::monitor {

// /api/curves: [{run, algo, uav, points: [[iteration, reward], ...]}]
std::string CurvesJson(const Recorder& r);
// /api/groups: the runs of one (scenario, algo) are the seeds of a group;
// per UAV and iteration the mean over the runs that reached it and its
// 95 % confidence interval (common/stats.h; lo = hi = mean for one run):
// [{scenario, algo, uav, runs: [run, ...],
//   points: [[iteration, mean, lo, hi, n, episodes], ...],
//   curves: [[[iteration, reward, episodes], ...] per run]}]
// episodes: played by the end of the iteration (the runs' mean in points),
// null where a run recorded no iteration_episodes.
std::string GroupsJson(const Recorder& r);
// /api/box: [{run, algo, uav, scenario, rewards: [...]}]
std::string BoxJson(const Recorder& r);
// /api/trace: [{run, worker, iteration, steps, uavs: [{agent, path}],
//              gus: [path], start_owner: [agent per GU], end_owner: [...],
//              owner: [[agent or -1 per GU] per step]}]  (owner: [] for
//              traces recorded without per-step pairing)
std::string TraceJson(const Recorder& r);

// Writes table.md / table.csv (final mean episode reward per UAV and
// algorithm, mean of the last 5 iterations, as the paper's Tables II-IV),
// curves.png, boxplot.png and trajectory.png (gnuplot) into out_dir.
Status WriteReport(const Recorder& r, const std::string& out_dir);

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_VIEWS_H_
