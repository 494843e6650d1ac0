#include "env/env.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "env/fast_math.h"
#include "env/rng.h"
#include "env/simd.h"

namespace gamatr::env {

namespace {

using Array = Eigen::Map<Eigen::ArrayXd>;
using ConstArray = Eigen::Map<const Eigen::ArrayXd>;

inline double Clip(double v, double lo, double hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

// sin and cos of 2 pi t[i] for t[i] in [0, 1), i < n: quadrant reduction and
// Taylor polynomials on [-pi/4, pi/4] (|error| < 1e-15). Plain arithmetic,
// so the same bits on every machine, and cheaper than the libm call. The
// quadrant is selected by comparisons rather than a branch, so the loop
// vectorises; each lane's operations are the scalar ones in the same order.
GAMATR_ENV_CLONES void SinCosTurns(int n, const double* t, double* s,
                                   double* c) {
  constexpr double kHalfPi = 1.57079632679489661923;
  constexpr double kInvSqrt2 = 0.70710678118654752440;
  for (int i = 0; i < n; ++i) {
    const double x = t[i] * 4.0;
    // q = floor(x) in {0, 1, 2, 3}.
    const double q = (x >= 1.0 ? 1.0 : 0.0) + (x >= 2.0 ? 1.0 : 0.0) +
                     (x >= 3.0 ? 1.0 : 0.0);
    const double f = (x - q - 0.5) * kHalfPi;  // in [-pi/4, pi/4)
    const double f2 = f * f;
    const double sp =
        f *
        (1 + f2 * (-1.0 / 6 +
                   f2 * (1.0 / 120 +
                         f2 * (-1.0 / 5040 +
                               f2 * (1.0 / 362880 +
                                     f2 * (-1.0 / 39916800 +
                                           f2 * (1.0 / 6227020800.0 +
                                                 f2 * (-1.0 /
                                                       1307674368000.0))))))));
    const double cp =
        1 +
        f2 *
            (-0.5 +
             f2 * (1.0 / 24 +
                   f2 * (-1.0 / 720 +
                         f2 * (1.0 / 40320 +
                               f2 * (-1.0 / 3628800 +
                                     f2 * (1.0 / 479001600.0 +
                                           f2 * (-1.0 / 87178291200.0 +
                                                 f2 * (1.0 /
                                                       20922789888000.0))))))));
    // Angle of the quadrant's middle, pi/4: rotate; quadrant q turns by
    // q x 90 degrees: odd q swaps (s, c) -> (c, -s), q >= 2 negates both.
    const double s0 = (sp + cp) * kInvSqrt2, c0 = (cp - sp) * kInvSqrt2;
    const bool odd = q == 1.0 || q == 3.0, neg = q >= 2.0;
    const double so = odd ? c0 : s0, co = odd ? -s0 : c0;
    s[i] = neg ? -so : so;
    c[i] = neg ? -co : co;
  }
}
}  // namespace

ObsLayout MakeObsLayout(int M, int N, bool margin, bool log_distance) {
  ObsLayout l;
  l.M = M;
  l.N = N;
  l.own_pos = 0;
  l.gu_base = ObsLayout::kOwnDim;
  l.margin = margin;
  l.gu_stride = margin ? 7 : 6;
  if (log_distance) l.gu_log_distance = l.gu_stride++;
  l.other_base = l.gu_base + l.gu_stride * N;
  l.other_stride = 4 + N;
  l.time = l.other_base + l.other_stride * (M - 1);
  l.order = l.time + 1;
  l.dim = l.order + 1;
  return l;
}

ObsLayout MakeObsLayout(const EnvParams& params) {
  return MakeObsLayout(params.M, params.N, params.obs_margin,
                       params.obs_log_distance);
}

int ObservationDim(int M, int N, bool margin, bool log_distance) {
  return MakeObsLayout(M, N, margin, log_distance).dim;
}

int ObservationDim(const EnvParams& params) {
  return MakeObsLayout(params).dim;
}

BatchEnv::BatchEnv(const Options& o)
    : p_(o.params),
      consts_(o.params),
      layout_(MakeObsLayout(o.params)),
      seed_(o.seed),
      first_env_id_(o.first_env_id),
      num_envs_(o.num_envs) {
  const int M = p_.M, N = p_.N;
  st_.resize(num_envs_);
  for (EnvState& s : st_) {
    s.uav_pos.assign(3 * M, 0.0);
    s.gu_x.assign(N, 0.0);
    s.gu_y.assign(N, 0.0);
    s.order.assign(M, 0);
    s.order_pos.assign(M, 0);
    s.taken.assign(N, 0);
    s.cur_pairing.assign(static_cast<size_t>(M) * N, 0);
    s.cur_pos.assign(3 * M, 0.0);
    s.last_pairing.assign(static_cast<size_t>(M) * N, 0);
    s.cur_pairing_f.assign(static_cast<size_t>(M) * N, 0.0f);
    s.last_pairing_f.assign(static_cast<size_t>(M) * N, 0.0f);
    s.last_pos.assign(3 * M, 0.0);
    s.result.assign(M, AgentStep{});
    s.gu_rate.assign(N, 0.0);
  }
  share_p_.assign(N, 0.0);
  share_b_.assign(N, 0.0);
  work_.assign(3 * N, 0.0);
  sys_mean_.assign(M, 0.0);
  sys_std_.assign(M, 0.0);
  sys_count_.assign(M, 0);
  rates_.assign(N, 0.0);
  b_hz_.assign(N, 0.0);
  log2_arg_.assign(N, 0.0);
  paired_.assign(M, 0);
  sin_.assign(N, 0.0);
  cos_.assign(N, 0.0);
  // Advance's compaction puts GUs no local UAV pairs at slot N and on.
  idx_.assign(2 * N, 0);
  gu_xy_.assign(4 * N, 0.0);
  u_p_.assign(2 * N, 0.0);
  u_b_.assign(2 * N, 0.0);
  owner_.assign(N, 0);
  slot_.assign(M + 1, 0);
  moved_.assign(M, 0);
  for (int e = 0; e < num_envs_; ++e) Reset(e, 0);
}

Status BatchEnv::Create(const Options& o, std::unique_ptr<BatchEnv>* out) {
  GAMATR_RETURN_IF_ERROR(o.params.Validate());
  if (o.num_envs < 1) {
    return Status::InvalidArgument("num_envs: must be >= 1 (got " +
                                   std::to_string(o.num_envs) + ")");
  }
  if (static_cast<uint64_t>(o.first_env_id) + o.num_envs > (1ull << 32)) {
    return Status::InvalidArgument("first_env_id: env ids exceed 2^32");
  }
  out->reset(new BatchEnv(o));
  return Status::Ok();
}

void BatchEnv::Reset(int e, uint32_t episode) {
  EnvState& s = st_[e];
  const int M = p_.M, N = p_.N;
  const double a = p_.area_half_m;
  s.episode = episode;
  s.step = 0;
  Counter c;
  c.env = env_id(e);
  c.episode = episode;
  c.step = 0;
  for (int m = 0; m < M; ++m) {
    c.entity = static_cast<uint32_t>(m);
    c.purpose = Purpose::kUavInit;
    c.block = 0;
    Uniform2 xy = Uniforms(seed_, c);
    c.block = 1;
    Uniform2 z = Uniforms(seed_, c);
    s.uav_pos[3 * m + 0] = -a + 2 * a * xy.a;
    s.uav_pos[3 * m + 1] = -a + 2 * a * xy.b;
    s.uav_pos[3 * m + 2] = p_.z_min_m + (p_.z_max_m - p_.z_min_m) * z.a;
  }
  c.block = 0;
  for (int n = 0; n < N; ++n) {
    c.entity = static_cast<uint32_t>(n);
    c.purpose = Purpose::kGuInit;
    Uniform2 xy = Uniforms(seed_, c);
    s.gu_x[n] = -a + 2 * a * xy.a;
    s.gu_y[n] = -a + 2 * a * xy.b;
  }
  // Before the first broadcast every agent knows the others' start positions
  // (they are counter-derived) and no pairing.
  std::copy(s.uav_pos.begin(), s.uav_pos.end(), s.last_pos.begin());
  std::fill(s.last_pairing.begin(), s.last_pairing.end(), 0);
  std::fill(s.last_pairing_f.begin(), s.last_pairing_f.end(), 0.0f);
  std::fill(s.result.begin(), s.result.end(), AgentStep{});
  std::fill(s.gu_rate.begin(), s.gu_rate.end(), 0.0);
  OpenStep(e);
}

Status BatchEnv::ResetAt(int e, uint32_t episode, int first_step) {
  if (e < 0 || e >= num_envs_) {
    return Status::InvalidArgument("env: out of range (got " +
                                   std::to_string(e) + ")");
  }
  if (first_step < 0 || first_step >= p_.T_max) {
    return Status::InvalidArgument("first_step: must be in [0, T_max) (got " +
                                   std::to_string(first_step) + ")");
  }
  Reset(e, episode);
  st_[e].step = first_step;
  OpenStep(e);  // the order of a random-order step depends on the step
  return Status::Ok();
}

void BatchEnv::DrawOrder(int e) {
  EnvState& s = st_[e];
  const int M = p_.M;
  for (int k = 0; k < M; ++k) s.order[k] = k;
  if (p_.random_order && M > 1) {
    Counter c;
    c.env = env_id(e);
    c.episode = s.episode;
    c.step = static_cast<uint32_t>(s.step);
    c.purpose = Purpose::kOrder;
    CounterStream rs(seed_, c);
    for (int k = M - 1; k > 0; --k) {  // Fisher-Yates
      int j = static_cast<int>(rs.Next() * (k + 1));
      if (j > k) j = k;
      std::swap(s.order[k], s.order[j]);
    }
  }
  for (int k = 0; k < M; ++k) s.order_pos[s.order[k]] = k;
}

void BatchEnv::OpenStep(int e) {
  EnvState& s = st_[e];
  s.num_bcast = 0;
  std::fill(s.taken.begin(), s.taken.end(), 0);
  DrawOrder(e);
}

int BatchEnv::NextAgent(int e) const {
  const EnvState& s = st_[e];
  return s.num_bcast < p_.M ? s.order[s.num_bcast] : -1;
}

Status BatchEnv::CheckTurn(int e, int agent) const {
  if (agent < 0 || agent >= p_.M) {
    return Status::InvalidArgument("agent: out of range (got " +
                                   std::to_string(agent) + ")");
  }
  if (NextAgent(e) != agent) {
    return Status::FailedPrecondition("agent " + std::to_string(agent) +
                                      ": not next in the pairing order "
                                      "(next is " +
                                      std::to_string(NextAgent(e)) + ")");
  }
  return Status::Ok();
}

Status BatchEnv::Mask(int e, int agent, PairingMask* mask) const {
  const EnvState& s = st_[e];
  if (!IsTurn(e, agent)) return CheckTurn(e, agent);
  return ComputePairingMask(s.taken.data(), p_.N, s.order_pos[agent], p_.M,
                            mask);
}

namespace {

// The six fields of GUs 0..c-1 into their blocks of kStride floats from g
// (the margin field, if any, is written later): rel, fm and near hold each
// GU's two fields of a pair (x, y; free, mine; near x, near y) side by
// side, so a block takes three copies of 8 bytes.
template <int kStride>
__attribute__((always_inline)) inline void StoreGuFields(int c,
                                                         const float* rel,
                                                         const float* fm,
                                                         const float* near,
                                                         float* __restrict g) {
  static_assert(ObsLayout::kGuRelY == ObsLayout::kGuRelX + 1 &&
                    ObsLayout::kGuMine == ObsLayout::kGuFree + 1 &&
                    ObsLayout::kGuNearY == ObsLayout::kGuNearX + 1,
                "the pairs of fields are adjacent");
  for (int i = 0; i < c; ++i) {
    float* b = g + i * kStride;
    std::memcpy(b + ObsLayout::kGuRelX, rel + 2 * i, 2 * sizeof(float));
    std::memcpy(b + ObsLayout::kGuFree, fm + 2 * i, 2 * sizeof(float));
    std::memcpy(b + ObsLayout::kGuNearX, near + 2 * i, 2 * sizeof(float));
  }
}

}  // namespace

GAMATR_ENV_CLONES void BatchEnv::Observe(int e, int agent, float* out) const {
  const EnvState& s = st_[e];
  const int M = p_.M, N = p_.N;
  const double a = p_.area_half_m;
  const double inv_a = 1.0 / a, inv_2a = 0.5 / a;
  const double z_mid = 0.5 * (p_.z_min_m + p_.z_max_m);
  const double z_half = 0.5 * (p_.z_max_m - p_.z_min_m);
  const double inv_zh = z_half > 0 ? 1.0 / z_half : 0.0;
  const double* me = &s.uav_pos[3 * agent];
  out[0] = static_cast<float>(me[0] * inv_a);
  out[1] = static_cast<float>(me[1] * inv_a);
  out[2] = static_cast<float>((me[2] - z_mid) * inv_zh);
  const double reach = p_.v_uav_max * p_.decision_interval_s;
  const double inv_r = reach > 0 ? 1.0 / reach : 0.0;
  // out[3], the altitude over one step's reach, is tanh'd with the first
  // chunk of near fields below.
  const float alt_near = static_cast<float>((me[2] - p_.z_min_m) * inv_r);
  const float* mine = &s.last_pairing_f[static_cast<size_t>(agent) * N];
  const double *gx = s.gu_x.data(), *gy = s.gu_y.data();
  const double mx = me[0], my = me[1];
  const uint8_t* taken = s.taken.data();
  const int stride = layout_.gu_stride;
  float* g = out + layout_.gu_base;
  // Per chunk of GUs: the fields in pairs into contiguous buffers (vector
  // loops over the GUs), one vectorised tanh over the near fields, then
  // every GU's block in one pass.
  constexpr int kChunk = 32;
  float rel[2 * kChunk], fm[2 * kChunk];
  float near[2 * kChunk + 1];               // per GU x then y; [altitude]
  for (int n0 = 0; n0 < N; n0 += kChunk) {  // N >= M >= 1
    const int c = std::min(kChunk, N - n0);
    const double *cx = gx + n0, *cy = gy + n0;
    for (int i = 0; i < c; ++i) {
      const double dx = cx[i] - mx, dy = cy[i] - my;
      rel[2 * i] = static_cast<float>(dx * inv_2a);
      rel[2 * i + 1] = static_cast<float>(dy * inv_2a);
      near[2 * i] = static_cast<float>(dx * inv_r);
      near[2 * i + 1] = static_cast<float>(dy * inv_r);
    }
    const uint8_t* ct = taken + n0;
    const float* cm = mine + n0;
    for (int i = 0; i < c; ++i) {
      // taken holds 0 / 1: converted, not branched on.
      fm[2 * i] = 1.0f - static_cast<float>(ct[i]);
      fm[2 * i + 1] = cm[i];
    }
    if (n0 == 0) {
      near[2 * c] = alt_near;
      TanhFloats(near, 2 * c + 1);
      out[3] = near[2 * c];
    } else {
      TanhFloats(near, 2 * c);
    }
    if (stride == 6) {
      StoreGuFields<6>(c, rel, fm, near, g);
    } else if (stride == 7) {
      StoreGuFields<7>(c, rel, fm, near, g);
    } else {
      StoreGuFields<8>(c, rel, fm, near, g);
    }
    g += c * stride;
  }
  if (layout_.has_margin()) {
    // The UAVs after `agent` in the order have not broadcast at this step:
    // their positions are the last broadcast ones.
    const int first_later = s.order_pos[agent] + 1;
    const double mz2 = me[2] * me[2];
    float margin[kChunk];
    g = out + layout_.gu_base + ObsLayout::kGuMargin;
    for (int n0 = 0; n0 < N; n0 += kChunk) {
      const int c = std::min(kChunk, N - n0);
      for (int i = 0; i < c; ++i) {
        const int n = n0 + i;
        const double dx = gx[n] - mx, dy = gy[n] - my;
        const double d_me = std::sqrt(dx * dx + dy * dy + mz2);
        double d_later = std::numeric_limits<double>::infinity();
        for (int k = first_later; k < M; ++k) {
          const double* u = &s.last_pos[3 * s.order[k]];
          const double ux = gx[n] - u[0], uy = gy[n] - u[1];
          d_later =
              std::min(d_later, std::sqrt(ux * ux + uy * uy + u[2] * u[2]));
        }
        // The last agent takes every free GU: margin 1 (tanh of +inf).
        margin[i] = first_later < M
                        ? static_cast<float>((d_later - d_me) * inv_r)
                        : 20.0f;
      }
      TanhFloats(margin, c);
      for (int i = 0; i < c; ++i, g += stride) *g = margin[i];
    }
  }
  if (layout_.gu_log_distance >= 0) {
    const double mz2 = me[2] * me[2];
    const double unit = inv_r > 0 ? inv_r : 1.0;  // metres if r is 0
    g = out + layout_.gu_base + layout_.gu_log_distance;
    for (int n = 0; n < N; ++n, g += stride) {
      const double dx = gx[n] - mx, dy = gy[n] - my;
      const double d = std::sqrt(dx * dx + dy * dy + mz2);
      // A UAV on the ground above its GU (z_min 0): the least distance
      // the rates use (channel.h clamps d^2 at 1e-4).
      *g = static_cast<float>(0.5 * std::log(std::max(d, 1e-2) * unit));
    }
  }
  float* o = out + layout_.other_base;
  for (int j = 0; j < M; ++j) {
    if (j == agent) continue;
    bool fresh = s.order_pos[j] < s.num_bcast;
    const double* pos = fresh ? &s.cur_pos[3 * j] : &s.last_pos[3 * j];
    const float* pair = fresh ? &s.cur_pairing_f[static_cast<size_t>(j) * N]
                              : &s.last_pairing_f[static_cast<size_t>(j) * N];
    o[0] = static_cast<float>(pos[0] * inv_a);
    o[1] = static_cast<float>(pos[1] * inv_a);
    o[2] = static_cast<float>((pos[2] - z_mid) * inv_zh);
    o[3] = fresh ? 1.0f : 0.0f;
    std::copy_n(pair, N, o + 4);
    o += layout_.other_stride;
  }
  out[layout_.time] =
      static_cast<float>(static_cast<double>(s.step) / p_.T_max);
  out[layout_.order] = static_cast<float>(
      M > 1 ? static_cast<double>(s.order_pos[agent]) / (M - 1) : 0.0);
}

GAMATR_ENV_CLONES Status BatchEnv::ApplyBroadcast(int e, int agent,
                                                  const uint8_t* pairing,
                                                  const double* pos) {
  EnvState& s = st_[e];
  const int N = p_.N;
  if (!IsTurn(e, agent)) return CheckTurn(e, agent);
  // The mask's constraints, checked without materialising the mask; the
  // slow path below only builds the error message.
  int num_free = N, count = 0, clash = 0;
  {
    const uint8_t* __restrict tk = s.taken.data();
    const uint8_t* __restrict pk = pairing;
    for (int n = 0; n < N; ++n) {
      const uint8_t taken = tk[n], pick = pk[n] != 0;
      num_free -= taken;
      count += pick;
      clash |= pick & taken;
    }
  }
  const int later = p_.M - 1 - s.order_pos[agent];
  const int lo = later == 0 ? num_free : 1;
  const int hi = num_free - later;
  if (clash || count < lo || count > hi) {
    std::vector<uint8_t> allowed(N);
    PairingMask mask;
    mask.allowed = allowed.data();
    GAMATR_RETURN_IF_ERROR(Mask(e, agent, &mask));
    return CheckPairing(pairing, N, mask)
        .WithContext("agent " + std::to_string(agent));
  }
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(pos[i])) {
      return Status::InvalidArgument("agent " + std::to_string(agent) +
                                     ": broadcast position is not finite");
    }
  }
  // Local restrict pointers: through the vectors' byte stores the compiler
  // would otherwise reload their data pointers at every GU.
  uint8_t* __restrict cur = &s.cur_pairing[static_cast<size_t>(agent) * N];
  float* __restrict cur_f = &s.cur_pairing_f[static_cast<size_t>(agent) * N];
  uint8_t* __restrict taken = s.taken.data();
  const uint8_t* __restrict pick = pairing;
  for (int n = 0; n < N; ++n) {
    const uint8_t b = pick[n] != 0;
    cur[n] = b;
    taken[n] |= b;
  }
  for (int n = 0; n < N; ++n) cur_f[n] = static_cast<float>(cur[n]);
  for (int i = 0; i < 3; ++i) {
    s.cur_pos[3 * agent + i] = pos[i];
    s.uav_pos[3 * agent + i] = pos[i];
  }
  ++s.num_bcast;
  return Status::Ok();
}

Status BatchEnv::SubmitPairing(int e, int agent, const uint8_t* pairing) {
  if (agent < 0 || agent >= p_.M) {
    return Status::InvalidArgument("agent: out of range (got " +
                                   std::to_string(agent) + ")");
  }
  double pos[3];
  std::copy_n(&st_[e].uav_pos[3 * agent], 3, pos);
  return ApplyBroadcast(e, agent, pairing, pos);
}

GAMATR_ENV_CLONES Status BatchEnv::Advance(int e, const AgentAction* actions,
                                           int count) {
  EnvState& s = st_[e];
  const int M = p_.M, N = p_.N;
  if (s.num_bcast != M) {
    return Status::FailedPrecondition("advance: only " +
                                      std::to_string(s.num_bcast) + " of " +
                                      std::to_string(M) + " pairings are in");
  }
  if (Done(e)) {
    return Status::FailedPrecondition("advance: episode is over; Reset first");
  }
  std::fill(moved_.begin(), moved_.end(), 0);
  for (int i = 0; i < count; ++i) {
    const AgentAction& act = actions[i];
    if (act.agent < 0 || act.agent >= M) {
      return Status::InvalidArgument("action: agent out of range (got " +
                                     std::to_string(act.agent) + ")");
    }
    if (moved_[act.agent]) {
      return Status::InvalidArgument("action: agent " +
                                     std::to_string(act.agent) + " twice");
    }
    moved_[act.agent] = 1;
    if (act.power_option < 1 || act.power_option > kNumAllocOptions) {
      return Status::InvalidArgument("power_option: must be 1-4 (got " +
                                     std::to_string(act.power_option) + ")");
    }
    if (act.bandwidth_option < 1 || act.bandwidth_option > kNumAllocOptions) {
      return Status::InvalidArgument("bandwidth_option: must be 1-4 (got " +
                                     std::to_string(act.bandwidth_option) +
                                     ")");
    }
    for (double v : act.velocity) {
      if (!std::isfinite(v)) {
        return Status::InvalidArgument("velocity: must be finite");
      }
    }
  }

  const double a = p_.area_half_m;
  const double T = p_.decision_interval_s;
  // Positions advance in dt sub-steps at a constant velocity; with box
  // clipping after every sub-step that equals one clipped move of v * T.
  const double reach = p_.v_uav_max * T;
  for (int i = 0; i < count; ++i) {
    const AgentAction& act = actions[i];
    double* pos = &s.uav_pos[3 * act.agent];
    pos[0] = Clip(pos[0] + Clip(act.velocity[0], -1, 1) * reach, -a, a);
    pos[1] = Clip(pos[1] + Clip(act.velocity[1], -1, 1) * reach, -a, a);
    pos[2] = Clip(pos[2] + Clip(act.velocity[2], -1, 1) * reach, p_.z_min_m,
                  p_.z_max_m);
  }

  Counter c;
  c.env = env_id(e);
  c.episode = s.episode;
  c.step = static_cast<uint32_t>(s.step);
  // One Philox call per GU: its speed and heading, and the U(0,1) draws of
  // the allocation options 1 and 4 for the UAV it is paired with.
  c.purpose = Purpose::kGuStep;
  double* su = u_p_.data();  // speed draws
  double* hu = u_b_.data();  // heading draws
  Uniforms4OverEntities(seed_, c, N, su, hu, share_p_.data(), share_b_.data());
  const double dv = p_.v_gu_max - p_.v_gu_min;
  double* sn = sin_.data();
  double* cs = cos_.data();
  SinCosTurns(N, hu, sn, cs);
  {
    // x += d cos, y += d sin, each clipped to [-a, a] (finite values: max
    // then min is the scalar Clip).
    const auto dist = (p_.v_gu_min + dv * ConstArray(su, N)) * T;
    Array gx(s.gu_x.data(), N), gy(s.gu_y.data(), N);
    gx = (gx + dist * ConstArray(cs, N)).max(-a).min(a);
    gy = (gy + dist * ConstArray(sn, N)).max(-a).min(a);
  }

  std::fill(s.gu_rate.begin(), s.gu_rate.end(), 0.0);
  for (int m = 0; m < M; ++m) s.result[m] = AgentStep{};
  // The GUs of every local UAV, one UAV (in the order of `actions`) after
  // another and each UAV's in GU order: a GU is paired with one UAV at
  // most, so they fit in N. owner[n] is 1 + the action whose UAV pairs GU
  // n, 0 if none does; slot[i] the next free place of action i's GUs.
  int* owner = owner_.data();
  std::fill(owner, owner + N, 0);
  int* slot = slot_.data();
  slot[0] = N;  // unpaired GUs land past the end
  int off = 0;
  for (int i = 0; i < count; ++i) {
    const uint8_t* pair =
        &s.cur_pairing[static_cast<size_t>(actions[i].agent) * N];
    int cnt = 0;
    for (int n = 0; n < N; ++n) {
      cnt += pair[n];
      owner[n] += pair[n] * (i + 1);
    }
    slot[i + 1] = off;
    paired_[i] = cnt;
    off += cnt;
  }
  {
    // One pass over the GUs without a branch on the (random) pairing.
    const double *gx = s.gu_x.data(), *gy = s.gu_y.data();
    int* idx = idx_.data();
    double *gxy = gu_xy_.data(), *up = u_p_.data(), *ub = u_b_.data();
    for (int n = 0; n < N; ++n) {
      const int k = slot[owner[n]]++;
      idx[k] = n;
      gxy[2 * k] = gx[n];
      gxy[2 * k + 1] = gy[n];
      up[k] = share_p_[n];
      ub[k] = share_b_[n];
    }
  }
  // The shares UAV by UAV, then the rates' log2 arguments and their log2
  // over all UAVs' GUs at once.
  off = 0;
  double *d2 = work_.data(), *sp = d2 + N, *sb = sp + N;
  for (int i = 0; i < count; ++i) {
    const AgentAction& act = actions[i];
    const int cnt = paired_[i];
    UavShareParts(p_, &s.uav_pos[3 * act.agent], &gu_xy_[2 * off], cnt,
                  static_cast<AllocOption>(act.power_option),
                  static_cast<AllocOption>(act.bandwidth_option), &u_p_[off],
                  &u_b_[off], d2 + off, sp + off, sb + off);
    off += cnt;
  }
  RateArgs(p_, consts_, off, d2, sp, sb, b_hz_.data(), log2_arg_.data());
  Log2Doubles(log2_arg_.data(), off);
  off = 0;
  for (int i = 0; i < count; ++i) {
    const int cnt = paired_[i];
    const UavRatesResult r =
        FinishRates(p_, cnt, &b_hz_[off], &log2_arg_[off], &rates_[off]);
    for (int k = off; k < off + cnt; ++k) s.gu_rate[idx_[k]] = rates_[k];
    s.result[actions[i].agent] =
        AgentStep{r.reward, r.mean_mbps, r.std_mbps, cnt};
    off += cnt;
  }
  if (p_.system_reward() && count == M) {
    for (int m = 0; m < M; ++m) {
      sys_mean_[m] = s.result[m].mean_mbps;
      sys_std_[m] = s.result[m].std_mbps;
      sys_count_[m] = s.result[m].num_paired;
    }
    const double r = SystemReward(sys_mean_.data(), sys_std_.data(),
                                  sys_count_.data(), M, p_.lambda);
    for (int m = 0; m < M; ++m) s.result[m].reward = r;
  }

  std::copy(s.cur_pairing.begin(), s.cur_pairing.end(), s.last_pairing.begin());
  std::copy(s.cur_pairing_f.begin(), s.cur_pairing_f.end(),
            s.last_pairing_f.begin());
  std::copy(s.cur_pos.begin(), s.cur_pos.end(), s.last_pos.begin());
  ++s.step;
  OpenStep(e);
  return Status::Ok();
}

}  // namespace gamatr::env
