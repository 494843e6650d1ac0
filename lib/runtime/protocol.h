// Constants both ends of the runtime protocol (sims and learner) use.
// Thread safety: constants.
#ifndef GAMATR_RUNTIME_PROTOCOL_H_
#define GAMATR_RUNTIME_PROTOCOL_H_

#include <cstdint>
#include <string>

namespace gamatr::runtime {

// Publish timeouts (seconds) on the reliable topics: how long a writer
// waits for the readers' acknowledgements before it reports a timeout.
constexpr double kTrajectoryPublishTimeoutS = 60;
constexpr double kMetricPublishTimeoutS = 5;
constexpr double kTracePublishTimeoutS = 10;
constexpr double kControlPublishTimeoutS = 30;
constexpr double kWeightsPublishTimeoutS = 30;
constexpr double kHelloPublishTimeoutS = 1;  // small and latched

// The env ids of worker group w: w * 65536 + 0 .. K - 1 (K <= 65536), so
// every env of a run has its own id and random streams.
constexpr uint32_t kEnvIdsPerWorker = 1u << 16;
inline uint32_t FirstEnvId(uint32_t worker) {
  return worker * kEnvIdsPerWorker;
}

// The order of learners (msg::Control epoch): by epoch, then by instance
// id, which breaks the tie of two that took the same epoch without sharing
// an epoch file. A sim follows the greatest it has seen; an active learner
// that sees a greater active one stands down.
inline bool LearnerAfter(uint64_t epoch, const std::string& learner,
                         uint64_t than_epoch, const std::string& than) {
  return epoch != than_epoch ? epoch > than_epoch : learner > than;
}

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_PROTOCOL_H_
