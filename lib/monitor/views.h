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
// /api/box: [{run, algo, uav, rewards: [...]}]
std::string BoxJson(const Recorder& r);
// /api/trace: [{run, worker, iteration, uavs: [{agent, path}], gus: [path],
//              start_owner: [agent per GU], end_owner: [...]}]
std::string TraceJson(const Recorder& r);

// Writes table.md / table.csv (final mean episode reward per UAV and
// algorithm, mean of the last 5 iterations, as the paper's Tables II-IV),
// curves.png, boxplot.png and trajectory.png (gnuplot) into out_dir.
Status WriteReport(const Recorder& r, const std::string& out_dir);

}  // namespace gamatr::monitor

#endif  // GAMATR_MONITOR_VIEWS_H_
