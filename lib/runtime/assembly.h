// Assembles the trajectory chunks of one worker group's iteration (M agents
// x T steps of the window x K envs) into a RolloutBatch, checking every chunk
// against the expected shape. Thread safety: not thread-safe.
#ifndef GAMATR_RUNTIME_ASSEMBLY_H_
#define GAMATR_RUNTIME_ASSEMBLY_H_

#include <vector>

#include "common/status.h"
#include "gamatr.pb.h"
#include "rl/batch.h"

namespace gamatr::runtime {

class GroupAssembly {
 public:
  // T: steps of the window; episode_length: T_max of the envs.
  GroupAssembly(int T, int K, int M, int N, int D, int64_t version,
                int episode_length);
  // Adds one chunk; an error (and nothing recorded) if it does not fit.
  Status Add(const msg::TrajectorySegment& s);
  bool Complete() const;
  const rl::RolloutBatch& batch() const { return batch_; }

 private:
  rl::RolloutBatch batch_;
  std::vector<std::vector<uint8_t>> have_;  // [agent][step]
  std::vector<uint8_t> have_final_;
};

}  // namespace gamatr::runtime

#endif  // GAMATR_RUNTIME_ASSEMBLY_H_
