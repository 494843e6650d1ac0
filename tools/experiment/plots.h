// The figures of `gamatr-experiment report`, drawn by gnuplot (pngcairo):
// reward curves with 95 % CI bands (the paper's Figs. 4, 7, 10), reward box
// plots (Figs. 6, 9, 11) and the trajectory and pairing of the last steps
// of an episode (Figs. 5, 8, 12).
// Thread safety: functions write files under DIR/report; not concurrent on
// one DIR.
#ifndef GAMATR_TOOLS_EXPERIMENT_PLOTS_H_
#define GAMATR_TOOLS_EXPERIMENT_PLOTS_H_

#include <string>

#include "common/status.h"
#include "grid.h"

namespace gamatr::experiment {

// report/curves-<scenario>.png: per UAV, each algorithm's mean episode
// reward over its finished seeds (each run a trailing mean over 20
// episodes) with its 95 % CI band, against episodes. Unfinished runs are
// left out of every figure.
Status PlotCurves(const Grid& g, const std::string& out,
                  const std::string& scenario, const ScenarioPlan& plan);

// report/box-<scenario>.png: per UAV, the distribution of each algorithm's
// per-iteration mean episode reward over the whole run, finished seeds
// pooled.
Status PlotBoxes(const Grid& g, const std::string& out,
                 const std::string& scenario, const ScenarioPlan& plan);

// report/profile-<scenario>.png and .csv: per method, the share of its
// (run, UAV) normalised scores above each threshold in `tau` (the
// performance profile of tools/experiment/robust.h).
Status PlotProfile(const std::string& out, const std::string& scenario,
                   const std::vector<std::string>& names,
                   const std::vector<double>& tau,
                   const std::vector<std::vector<double>>& share);

// report/trajectory-<scenario>-<algo>.png from the trace.csv of the first
// seed that has one (gamatr-train --trace): the UAVs' and GUs' paths over
// the traced steps, each GU labelled "GU n(a,b)" with the UAV serving it
// at the first and at the last traced step. *drawn: whether a trace was
// found.
Status PlotTrajectory(const Grid& g, const std::string& out,
                      const std::string& scenario, const std::string& algo,
                      bool* drawn);

}  // namespace gamatr::experiment

#endif  // GAMATR_TOOLS_EXPERIMENT_PLOTS_H_
