// The reports' figures: one gnuplot runner and terminal header for
// `gamatr-monitor report` (monitor/views.h) and `gamatr-experiment report`
// (tools/experiment/plots.h).
// Thread safety: Gnuplot writes fixed file names in `dir`: one call per
// directory at a time.
#ifndef GAMATR_COMMON_GNUPLOT_H_
#define GAMATR_COMMON_GNUPLOT_H_

#include <string>

#include "common/status.h"

namespace gamatr {

// "set terminal pngcairo" of width x height writing `png`, with plain-text
// labels (run names hold '_', a subscript in gnuplot's enhanced mode).
std::string GnuplotPng(const std::string& png, int width, int height);

// Runs gnuplot on `script` (written to dir/.plot.gp, its errors to
// dir/.gnuplot.err; both removed on success). The error holds gnuplot's
// message.
Status Gnuplot(const std::string& dir, const std::string& script);

}  // namespace gamatr

#endif  // GAMATR_COMMON_GNUPLOT_H_
