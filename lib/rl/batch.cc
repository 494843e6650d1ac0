#include "rl/batch.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "env/channel.h"
#include "env/rng.h"

namespace gamatr::rl {

void RolloutBatch::Resize(int t, int e, int m, int n, int d) {
  T = t;
  E = e;
  M = m;
  N = n;
  D = d;
  const size_t steps = static_cast<size_t>(T) * E * M;
  obs.assign(static_cast<size_t>(T + 1) * E * M * D, 0.f);
  vel.assign(steps * 3, 0.f);
  pairing.assign(steps * N, 0);
  allowed.assign(steps * N, 0);
  count_lo.assign(steps, 0);
  count_hi.assign(steps, 0);
  power.assign(steps, 0);
  bandwidth.assign(steps, 0);
  logp.assign(steps, 0.f);
  reward.assign(steps, 0.f);
  mean_rate.assign(steps, 0.f);
  std_rate.assign(steps, 0.f);
}

Status RolloutBatch::Validate() const {
  if (T < 1 || E < 1 || M < 1 || N < M || D < 1) {
    return Status::InvalidArgument(
        "batch: bad shape T=" + std::to_string(T) + " E=" + std::to_string(E) +
        " M=" + std::to_string(M) + " N=" + std::to_string(N) +
        " D=" + std::to_string(D));
  }
  const size_t steps = static_cast<size_t>(T) * E * M;
  auto size_is = [](const char* f, size_t got, size_t want) {
    return got == want
               ? Status::Ok()
               : Status::InvalidArgument(std::string("batch.") + f + ": size " +
                                         std::to_string(got) + ", expected " +
                                         std::to_string(want));
  };
  GAMATR_RETURN_IF_ERROR(
      size_is("obs", obs.size(), static_cast<size_t>(T + 1) * E * M * D));
  GAMATR_RETURN_IF_ERROR(size_is("vel", vel.size(), steps * 3));
  GAMATR_RETURN_IF_ERROR(size_is("pairing", pairing.size(), steps * N));
  GAMATR_RETURN_IF_ERROR(size_is("allowed", allowed.size(), steps * N));
  GAMATR_RETURN_IF_ERROR(size_is("count_lo", count_lo.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("count_hi", count_hi.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("power", power.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("bandwidth", bandwidth.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("logp", logp.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("reward", reward.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("mean_rate", mean_rate.size(), steps));
  GAMATR_RETURN_IF_ERROR(size_is("std_rate", std_rate.size(), steps));
  for (size_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(obs[i]))
      return Status::InvalidArgument("batch.obs: not finite");
  }
  for (size_t s = 0; s < steps; ++s) {
    if (power[s] < 0 || power[s] > 3)
      return Status::InvalidArgument("batch.power: outside 0-3");
    if (bandwidth[s] < 0 || bandwidth[s] > 3) {
      return Status::InvalidArgument("batch.bandwidth: outside 0-3");
    }
    if (!std::isfinite(reward[s]) || !std::isfinite(logp[s])) {
      return Status::InvalidArgument("batch.reward: not finite");
    }
    int count = 0, free = 0;
    for (int n = 0; n < N; ++n) {
      uint8_t x = pairing[s * N + n], a = allowed[s * N + n];
      if (x > 1 || a > 1)
        return Status::InvalidArgument("batch.pairing: not 0/1");
      if (x && !a)
        return Status::InvalidArgument(
            "batch.pairing: takes a GU outside its mask");
      count += x;
      free += a;
    }
    if (count_lo[s] < 1 || count_lo[s] > count_hi[s] || count_hi[s] > free ||
        count < count_lo[s] || count > count_hi[s]) {
      return Status::InvalidArgument(
          "batch.count_lo: pairing count outside its window");
    }
  }
  for (size_t i = 0; i < vel.size(); ++i) {
    if (!std::isfinite(vel[i]))
      return Status::InvalidArgument("batch.vel: not finite");
  }
  return Status::Ok();
}

namespace {
template <typename V>
void AppendEnvs(V* dst, const V& src, size_t per_step_dst, size_t per_step_src,
                int rows) {
  // Interleave along the env axis: rows are time steps.
  V out;
  out.reserve(dst->size() + src.size());
  for (int t = 0; t < rows; ++t) {
    out.insert(out.end(), dst->begin() + t * per_step_dst,
               dst->begin() + (t + 1) * per_step_dst);
    out.insert(out.end(), src.begin() + t * per_step_src,
               src.begin() + (t + 1) * per_step_src);
  }
  *dst = std::move(out);
}
}  // namespace

Status RolloutBatch::Append(const RolloutBatch& o) {
  if (E == 0) {
    *this = o;
    return Status::Ok();
  }
  if (o.T != T || o.M != M || o.N != N || o.D != D ||
      o.episode_length != episode_length) {
    return Status::InvalidArgument(
        "batch: cannot append a batch of another shape");
  }
  const size_t a = static_cast<size_t>(E) * M, b = static_cast<size_t>(o.E) * M;
  AppendEnvs(&obs, o.obs, a * D, b * D, T + 1);
  AppendEnvs(&vel, o.vel, a * 3, b * 3, T);
  AppendEnvs(&pairing, o.pairing, a * N, b * N, T);
  AppendEnvs(&allowed, o.allowed, a * N, b * N, T);
  AppendEnvs(&count_lo, o.count_lo, a, b, T);
  AppendEnvs(&count_hi, o.count_hi, a, b, T);
  AppendEnvs(&power, o.power, a, b, T);
  AppendEnvs(&bandwidth, o.bandwidth, a, b, T);
  AppendEnvs(&logp, o.logp, a, b, T);
  AppendEnvs(&reward, o.reward, a, b, T);
  AppendEnvs(&mean_rate, o.mean_rate, a, b, T);
  AppendEnvs(&std_rate, o.std_rate, a, b, T);
  E += o.E;
  return Status::Ok();
}

std::vector<double> RolloutBatch::MeanEpisodeReward() const {
  std::vector<double> out(M, 0.0);
  for (int t = 0; t < T; ++t)
    for (int e = 0; e < E; ++e)
      for (int m = 0; m < M; ++m) out[m] += reward[StepIndex(t, e, m)];
  if (episode_length > 0 && episode_length != T) {
    const double scale = static_cast<double>(episode_length) / T;
    for (double& v : out) v = v / E * scale;
  } else {
    for (double& v : out) v /= E;
  }
  return out;
}

std::vector<double> RolloutBatch::MeanPairedGus() const {
  std::vector<double> out(M, 0.0);
  for (int t = 0; t < T; ++t)
    for (int e = 0; e < E; ++e)
      for (int m = 0; m < M; ++m) {
        const uint8_t* p = &pairing[StepIndex(t, e, m) * N];
        for (int n = 0; n < N; ++n) out[m] += p[n];
      }
  const double steps = static_cast<double>(T) * E;
  for (double& v : out) v = steps > 0 ? v / steps : 0.0;
  return out;
}

Status WriteBatchDump(const RolloutBatch& b, const std::string& path) {
  const std::filesystem::path parent =
      std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) return Status::IoError(parent.string() + ": " + ec.message());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::IoError(path + ": cannot write");
  const int32_t shape[5] = {b.T, b.E, b.M, b.N, b.D};
  out.write(reinterpret_cast<const char*>(shape), sizeof shape);
  out.write(reinterpret_cast<const char*>(b.obs.data()),
            sizeof(float) * b.obs.size());
  out.write(reinterpret_cast<const char*>(b.reward.data()),
            sizeof(float) * b.reward.size());
  return out ? Status::Ok() : Status::IoError(path + ": write failed");
}

void ApplySystemReward(double lambda, RolloutBatch* b) {
  const int M = b->M, N = b->N;
  std::vector<double> mean(M), sd(M);
  std::vector<int> count(M);
  for (int t = 0; t < b->T; ++t) {
    for (int e = 0; e < b->E; ++e) {
      const size_t s0 = b->StepIndex(t, e, 0);
      for (int m = 0; m < M; ++m) {
        mean[m] = b->mean_rate[s0 + m];
        sd[m] = b->std_rate[s0 + m];
        int c = 0;
        const uint8_t* p = &b->pairing[(s0 + m) * N];
        for (int n = 0; n < N; ++n) c += p[n];
        count[m] = c;
      }
      const float r = static_cast<float>(
          env::SystemReward(mean.data(), sd.data(), count.data(), M, lambda));
      for (int m = 0; m < M; ++m) b->reward[s0 + m] = r;
    }
  }
}

std::vector<int64_t> MinibatchOrder(uint64_t seed, int64_t update, int epoch,
                                    int64_t units) {
  std::vector<int64_t> perm(static_cast<size_t>(std::max<int64_t>(units, 0)));
  for (size_t u = 0; u < perm.size(); ++u) perm[u] = static_cast<int64_t>(u);
  env::Counter c;
  c.env = 0xFFFFFFFFu;  // reserved: not an env id
  c.episode = static_cast<uint32_t>(update);
  c.step = static_cast<uint32_t>(epoch);
  c.purpose = env::Purpose::kMinibatch;
  env::CounterStream rs(seed, c);
  for (int64_t u = units - 1; u > 0; --u) {
    const int64_t j =
        std::min<int64_t>(u, static_cast<int64_t>(rs.Next() * (u + 1)));
    std::swap(perm[u], perm[j]);
  }
  return perm;
}

std::string BatchDumpPath(const std::string& dir, int64_t iteration) {
  return dir + "/batch-" + std::to_string(iteration) + ".bin";
}

}  // namespace gamatr::rl
