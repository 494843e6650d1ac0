#include "runtime/trajectory.h"

#include <cstring>

namespace gamatr::runtime {

namespace {

std::string Int16Bytes(const std::vector<int16_t>& v, size_t n) {
  std::string out(2 * n, '\0');
  for (size_t i = 0; i < n; ++i) {
    const uint16_t u = static_cast<uint16_t>(v[i]);
    out[2 * i] = static_cast<char>(u & 0xFF);
    out[2 * i + 1] = static_cast<char>(u >> 8);
  }
  return out;
}

int16_t Int16At(const std::string& v, size_t k) {
  return static_cast<int16_t>(static_cast<uint8_t>(v[2 * k]) |
                              (static_cast<uint8_t>(v[2 * k + 1]) << 8));
}

template <typename T>
std::string Bytes(const std::vector<T>& v, size_t n) {
  return std::string(reinterpret_cast<const char*>(v.data()), n);
}

Status Size(const char* field, size_t got, size_t want) {
  if (got == want) return Status::Ok();
  return Status::InvalidArgument("segment: " + std::string(field) + " has " +
                                 std::to_string(got) + " values, expected " +
                                 std::to_string(want));
}

}  // namespace

void EncodeSegment(const SegmentMeta& meta, const rl::RolloutBatch& c, int n,
                   msg::TrajectorySegment* s) {
  const int K = c.E, N = c.N, D = c.D;
  const size_t rows = static_cast<size_t>(n) * K;
  s->Clear();
  s->set_run(meta.run);
  s->set_worker(meta.worker);
  s->set_agent(meta.agent);
  s->set_policy_version(meta.policy_version);
  s->set_iteration(meta.iteration);
  s->set_episode(meta.episode);
  s->set_step_begin(static_cast<uint32_t>(meta.step_begin));
  s->set_num_steps(static_cast<uint32_t>(n));
  s->set_num_envs(static_cast<uint32_t>(K));
  s->set_num_gus(static_cast<uint32_t>(N));
  s->set_obs_dim(static_cast<uint32_t>(D));
  s->set_start_id(meta.start_id);
  for (uint32_t id : meta.env_ids) s->add_env_ids(id);
  s->mutable_obs()->Add(c.obs.data(), c.obs.data() + rows * D);
  s->mutable_vel()->Add(c.vel.data(), c.vel.data() + rows * 3);
  s->set_pairing(Bytes(c.pairing, rows * N));
  s->set_allowed(Bytes(c.allowed, rows * N));
  s->set_count_lo(Int16Bytes(c.count_lo, rows));
  s->set_count_hi(Int16Bytes(c.count_hi, rows));
  s->set_power(Bytes(c.power, rows));
  s->set_bandwidth(Bytes(c.bandwidth, rows));
  s->mutable_logp()->Add(c.logp.data(), c.logp.data() + rows);
  s->mutable_reward()->Add(c.reward.data(), c.reward.data() + rows);
  s->mutable_mean_rate()->Add(c.mean_rate.data(), c.mean_rate.data() + rows);
  s->mutable_std_rate()->Add(c.std_rate.data(), c.std_rate.data() + rows);
  std::string done(rows, '\0');
  if (meta.final) {
    if (meta.time_limit) {
      for (int e = 0; e < K; ++e) done[static_cast<size_t>(n - 1) * K + e] = 1;
      s->set_time_limit(true);
    }
    s->set_final(true);
    const float* fo = &c.obs[c.StepIndex(n, 0, 0) * D];
    s->mutable_final_obs()->Add(fo, fo + static_cast<size_t>(K) * D);
  }
  s->set_done(done);
}

Status CheckSegment(const msg::TrajectorySegment& s,
                    const rl::RolloutBatch& b) {
  if (s.agent() >= static_cast<uint32_t>(b.M))
    return Status::InvalidArgument("segment: agent out of range");
  if (static_cast<int>(s.num_envs()) != b.E ||
      static_cast<int>(s.num_gus()) != b.N ||
      static_cast<int>(s.obs_dim()) != b.D) {
    return Status::InvalidArgument(
        "segment: shape (K, N, D) differs from the group's");
  }
  const int64_t t0 = s.step_begin(), n = s.num_steps();
  if (n < 1 || t0 + n > b.T)
    return Status::InvalidArgument("segment: steps out of range");
  const size_t rows = static_cast<size_t>(n) * b.E;
  const size_t N = b.N, D = b.D;
  GAMATR_RETURN_IF_ERROR(Size("obs", s.obs_size(), rows * D));
  GAMATR_RETURN_IF_ERROR(Size("vel", s.vel_size(), rows * 3));
  GAMATR_RETURN_IF_ERROR(Size("pairing", s.pairing().size(), rows * N));
  GAMATR_RETURN_IF_ERROR(Size("allowed", s.allowed().size(), rows * N));
  GAMATR_RETURN_IF_ERROR(Size("count_lo", s.count_lo().size(), rows * 2));
  GAMATR_RETURN_IF_ERROR(Size("count_hi", s.count_hi().size(), rows * 2));
  GAMATR_RETURN_IF_ERROR(Size("power", s.power().size(), rows));
  GAMATR_RETURN_IF_ERROR(Size("bandwidth", s.bandwidth().size(), rows));
  GAMATR_RETURN_IF_ERROR(Size("logp", s.logp_size(), rows));
  GAMATR_RETURN_IF_ERROR(Size("reward", s.reward_size(), rows));
  GAMATR_RETURN_IF_ERROR(Size("mean_rate", s.mean_rate_size(), rows));
  GAMATR_RETURN_IF_ERROR(Size("std_rate", s.std_rate_size(), rows));
  if (s.final()) {
    GAMATR_RETURN_IF_ERROR(
        Size("final_obs", s.final_obs_size(), static_cast<size_t>(b.E) * D));
  }
  return Status::Ok();
}

void DecodeSegment(const msg::TrajectorySegment& s, rl::RolloutBatch* b) {
  const int m = static_cast<int>(s.agent()),
            t0 = static_cast<int>(s.step_begin());
  const int n = static_cast<int>(s.num_steps()), K = b->E, N = b->N, D = b->D;
  for (int i = 0; i < n; ++i) {
    for (int e = 0; e < K; ++e) {
      const size_t src = static_cast<size_t>(i) * K + e;
      const size_t dst = b->StepIndex(t0 + i, e, m);
      std::memcpy(&b->obs[dst * D], s.obs().data() + src * D,
                  sizeof(float) * D);
      std::memcpy(&b->vel[dst * 3], s.vel().data() + src * 3,
                  sizeof(float) * 3);
      std::memcpy(&b->pairing[dst * N], s.pairing().data() + src * N, N);
      std::memcpy(&b->allowed[dst * N], s.allowed().data() + src * N, N);
      b->count_lo[dst] = Int16At(s.count_lo(), src);
      b->count_hi[dst] = Int16At(s.count_hi(), src);
      b->power[dst] = static_cast<int8_t>(s.power()[src]);
      b->bandwidth[dst] = static_cast<int8_t>(s.bandwidth()[src]);
      b->logp[dst] = s.logp(static_cast<int>(src));
      b->reward[dst] = s.reward(static_cast<int>(src));
      b->mean_rate[dst] = s.mean_rate(static_cast<int>(src));
      b->std_rate[dst] = s.std_rate(static_cast<int>(src));
    }
  }
  if (!s.final()) return;
  for (int e = 0; e < K; ++e) {
    std::memcpy(&b->obs[b->StepIndex(b->T, e, m) * D],
                s.final_obs().data() + static_cast<size_t>(e) * D,
                sizeof(float) * D);
  }
}

}  // namespace gamatr::runtime
