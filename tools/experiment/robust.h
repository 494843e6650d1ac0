// The report's statistics that tell algorithms apart (common/robust_stats.h,
// the rliable protocol): per scenario, every run's final reward normalised
// per UAV by greedy-search's mean final reward for the same UAV over the
// grid's seeds (and the sum by greedy-search's summed reward), then
//   report/robust-<scenario>.{md,csv}: per method, the IQM over runs of each
//     UAV's normalised score, of the sum, and over all UAVs (tasks = UAVs),
//     each with its stratified-bootstrap 95 % interval;
//   report/improvement-<scenario>.{md,csv}: the probability of improvement
//     of ga-matr (or of the grid's first algorithm) over each other method,
//     per UAV and over all UAVs, with intervals;
//   report/profile-<scenario>.png (and .csv): the performance profile, the
//     share of (run, UAV) scores above each threshold tau;
// and from the evaluation of report --evaluate (grid.h, RunEvalDir), where
// every run's final policy and every built-in policy play the same
// evaluation episodes, so each score is normalised by greedy-search's
// reward on the same worlds (paired, with no exploration in the
// deterministic mode):
//   report/evaluation-<scenario>.{md,csv}: per method the reward per UAV
//     (mean +- 95 % CI, sampled and deterministic) and the IQM tables of
//     the normalised scores in both modes;
//   report/improvement-eval-<scenario>.{md,csv}: the probability of
//     improvement on those scores.
// Thread safety: writes files under DIR/report; not concurrent on one DIR.
#ifndef GAMATR_TOOLS_EXPERIMENT_ROBUST_H_
#define GAMATR_TOOLS_EXPERIMENT_ROBUST_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "grid.h"

namespace gamatr::experiment {

// `last`: iterations averaged per learner run (as the reward table).
// *written: the names of the files it wrote under out/report/ (none
// without a greedy-search rollout to normalise by).
Status RobustReport(const Grid& g, const std::string& out,
                    const std::string& scenario, int M, int last,
                    std::vector<std::string>* written);

// The evaluation tables of `episodes` evaluation episodes; none (and a
// line saying so) without greedy-search's evaluation.
Status EvaluationReport(const Grid& g, const std::string& out,
                        const std::string& scenario, int M, int episodes,
                        std::vector<std::string>* written);

}  // namespace gamatr::experiment

#endif  // GAMATR_TOOLS_EXPERIMENT_ROBUST_H_
