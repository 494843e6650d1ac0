// The final rewards of a grid's runs, as `gamatr-experiment report`'s
// tables read them: a learner's mean over the last iterations of its
// learning curve, a built-in policy's rollout.
// Thread safety: pure functions of the files they read.
#ifndef GAMATR_TOOLS_EXPERIMENT_FINALS_H_
#define GAMATR_TOOLS_EXPERIMENT_FINALS_H_

#include <string>
#include <vector>

#include "common/stats.h"
#include "grid.h"

namespace gamatr::experiment {

struct Final {
  std::vector<double> reward, gus;  // per UAV; gus NaN if not recorded
};

// Mean over the last `last` rows of a learning curve.
bool FinalOfCsv(const std::string& path, int M, int last, Final* f);
// A `gamatr-env rollout` output: "uav k: mean_episode_reward X ...".
bool FinalOfRollout(const std::string& path, int M, Final* f);
// The finals of every seed of `method` found in the grid: a built-in
// policy's rollout.txt, or a finished learner run's last `last` iterations.
std::vector<Final> FinalsOf(const Grid& g, const std::string& out,
                            const std::string& scenario,
                            const std::string& method, int M, int last);
// "mean ± half-width" with `decimals`, the mean alone for n < 2, "-" for
// none.
std::string Cell(const MeanCi& c, int decimals);

}  // namespace gamatr::experiment

#endif  // GAMATR_TOOLS_EXPERIMENT_FINALS_H_
