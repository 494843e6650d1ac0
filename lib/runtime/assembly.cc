#include "runtime/assembly.h"

#include <string>

#include "runtime/trajectory.h"

namespace gamatr::runtime {

GroupAssembly::GroupAssembly(int T, int K, int M, int N, int D, int64_t version,
                             int episode_length) {
  batch_.Resize(T, K, M, N, D);
  batch_.policy_version = version;
  batch_.episode_length = episode_length;
  have_.assign(M, std::vector<uint8_t>(T, 0));
  have_final_.assign(M, 0);
}

Status GroupAssembly::Add(const msg::TrajectorySegment& s) {
  rl::RolloutBatch& b = batch_;
  GAMATR_RETURN_IF_ERROR(CheckSegment(s, b));
  if (s.policy_version() != b.policy_version) {
    return Status::FailedPrecondition("segment: stale policy version " +
                                      std::to_string(s.policy_version()));
  }
  const int m = static_cast<int>(s.agent()),
            t0 = static_cast<int>(s.step_begin()),
            n = static_cast<int>(s.num_steps());
  for (int t = t0; t < t0 + n; ++t) {
    if (have_[m][t])
      return Status::InvalidArgument("segment: step " + std::to_string(t) +
                                     " twice");
  }
  DecodeSegment(s, &b);
  for (int t = t0; t < t0 + n; ++t) have_[m][t] = 1;
  if (s.final()) have_final_[m] = 1;
  return Status::Ok();
}

bool GroupAssembly::Complete() const {
  for (size_t m = 0; m < have_.size(); ++m) {
    if (!have_final_[m]) return false;
    for (uint8_t h : have_[m])
      if (!h) return false;
  }
  return true;
}

}  // namespace gamatr::runtime
