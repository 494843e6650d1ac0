#include "runtime/assembly.h"

#include <cstring>
#include <string>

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
  const int m = static_cast<int>(s.agent());
  const int t0 = static_cast<int>(s.step_begin()),
            n = static_cast<int>(s.num_steps());
  if (m < 0 || m >= b.M)
    return Status::InvalidArgument("segment: agent out of range");
  if (static_cast<int>(s.num_envs()) != b.E ||
      static_cast<int>(s.num_gus()) != b.N ||
      static_cast<int>(s.obs_dim()) != b.D) {
    return Status::InvalidArgument(
        "segment: shape (K, N, D) differs from the group's");
  }
  if (t0 < 0 || n < 1 || t0 + n > b.T)
    return Status::InvalidArgument("segment: steps out of range");
  if (s.policy_version() != b.policy_version) {
    return Status::FailedPrecondition("segment: stale policy version " +
                                      std::to_string(s.policy_version()));
  }
  for (int t = t0; t < t0 + n; ++t) {
    if (have_[m][t])
      return Status::InvalidArgument("segment: step " + std::to_string(t) +
                                     " twice");
  }
  const int K = b.E, N = b.N, D = b.D;
  for (int i = 0; i < n; ++i) {
    const int t = t0 + i;
    for (int e = 0; e < K; ++e) {
      const size_t src = static_cast<size_t>(i) * K + e;
      const size_t dst = b.StepIndex(t, e, m);
      std::memcpy(&b.obs[dst * D], s.obs().data() + src * D, sizeof(float) * D);
      std::memcpy(&b.vel[dst * 3], s.vel().data() + src * 3, sizeof(float) * 3);
      std::memcpy(&b.pairing[dst * N], s.pairing().data() + src * N, N);
      std::memcpy(&b.allowed[dst * N], s.allowed().data() + src * N, N);
      auto i16 = [](const std::string& v, size_t k) {
        return static_cast<int16_t>(static_cast<uint8_t>(v[2 * k]) |
                                    (static_cast<uint8_t>(v[2 * k + 1]) << 8));
      };
      b.count_lo[dst] = i16(s.count_lo(), src);
      b.count_hi[dst] = i16(s.count_hi(), src);
      b.power[dst] = static_cast<int8_t>(s.power()[src]);
      b.bandwidth[dst] = static_cast<int8_t>(s.bandwidth()[src]);
      b.logp[dst] = s.logp(static_cast<int>(src));
      b.reward[dst] = s.reward(static_cast<int>(src));
      b.mean_rate[dst] = s.mean_rate(static_cast<int>(src));
      b.std_rate[dst] = s.std_rate(static_cast<int>(src));
    }
    have_[m][t] = 1;
  }
  if (s.final()) {
    for (int e = 0; e < K; ++e) {
      std::memcpy(&b.obs[b.StepIndex(b.T, e, m) * D],
                  s.final_obs().data() + static_cast<size_t>(e) * D,
                  sizeof(float) * D);
    }
    have_final_[m] = 1;
  }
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
