#include "rl/policy_net.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "env/policies.h"

namespace gamatr::rl {

namespace {

constexpr float kNormEps = 1e-5f;  // torch::nn::LayerNorm's default

using RowMatrix =
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MapRow = Eigen::Map<RowMatrix>;
using MapConstRow = Eigen::Map<const RowMatrix>;

// x[K x n] <- LayerNorm over each row (biased variance, as LibTorch).
void LayerNorm(const std::vector<float>& w, const std::vector<float>& b,
               MapRow* x) {
  const int n = static_cast<int>(x->cols());
  Eigen::Map<const Eigen::RowVectorXf> wv(w.data(), n), bv(b.data(), n);
  for (int k = 0; k < x->rows(); ++k) {
    auto row = x->row(k);
    const float mean = row.mean();
    const float var = (row.array() - mean).square().mean();
    const float inv = 1.0f / std::sqrt(var + kNormEps);
    row = ((row.array() - mean) * inv * wv.array() + bv.array()).matrix();
  }
}

// y[K x out] = x W^T + b.
template <typename X>
void Affine(const std::vector<float>& weight, const std::vector<float>& bias,
            int in, int out, const X& x, MapRow* y) {
  MapConstRow w(weight.data(), out, in);
  Eigen::Map<const Eigen::RowVectorXf> bv(bias.data(), out);
  y->noalias() = x * w.transpose();
  y->rowwise() += bv;
}

// A growable buffer per element type and Tag, per thread: a net's Forward
// keeps no state, and acting allocates nothing once the buffers have grown.
enum BufferTag { kActivationA, kActivationB, kPoolScores, kPairingDp, kGuSet };
template <typename T, BufferTag Tag>
std::vector<T>& ThreadBuffer(size_t n) {
  thread_local std::vector<T> v;
  if (v.size() < n) v.resize(n);
  return v;
}

// bias + weight . block of a Linear(S, 1) on one GU's observation block: the
// score of the shared pairing term and of the velocity pool.
float GuScore(const std::vector<float>& weight, float bias, const float* block,
              int S) {
  float v = bias;
  for (int i = 0; i < S; ++i) v += weight[i] * block[i];
  return v;
}

// log softmax(logits)[i] of one row of n logits.
float LogSoftmaxAt(const float* logits, int n, int i) {
  float mx = logits[0];
  for (int j = 1; j < n; ++j) mx = std::max(mx, logits[j]);
  float s = 0;
  for (int j = 0; j < n; ++j) s += std::exp(logits[j] - mx);
  return logits[i] - mx - std::log(s);
}

}  // namespace

Status PolicyNetOptions::Validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status::InvalidArgument("policy net: " + field + ": " + why);
  };
  if (obs_dim < 1) return bad("obs_dim", "must be >= 1");
  if (num_gus < 1) return bad("num_gus", "must be >= 1");
  for (int64_t h : hidden) {
    if (h < 1) return bad("hidden", "every width must be >= 1");
  }
  if (gu_set < 0) return bad("gu_set", "must be >= 0 (0: none)");
  if (pair_shared || vel_pool || gu_set > 0) {
    const char* term = pair_shared ? "pair_shared"
                       : vel_pool  ? "vel_pool"
                                   : "gu_set";
    if (gu_stride < 1)
      return bad("gu_stride", std::string("must be >= 1 with ") + term);
    if (gu_base < 0 ||
        gu_base + static_cast<int64_t>(num_gus) * gu_stride > obs_dim)
      return bad("gu_base", "the GU blocks end past obs_dim (" +
                                std::to_string(obs_dim) + ")");
  }
  if (!residual.empty()) {
    std::unique_ptr<env::Policy> base;
    const Status st = env::MakeResidualBase(residual, &base);
    if (!st.ok()) return bad("residual", st.message());
  }
  return Status::Ok();
}

bool SameShape(const PolicyNetOptions& a, const PolicyNetOptions& b) {
  return a.obs_dim == b.obs_dim && a.num_gus == b.num_gus &&
         a.hidden == b.hidden && a.gu_base == b.gu_base &&
         a.gu_stride == b.gu_stride && a.pair_shared == b.pair_shared &&
         a.vel_pool == b.vel_pool && a.gu_set == b.gu_set &&
         a.residual == b.residual;
}

PolicyNet::PolicyNet(const PolicyNetOptions& o) : options_(o) {
  auto linear = [](int in, int out) {
    Linear l;
    l.in = in;
    l.out = out;
    l.weight.assign(static_cast<size_t>(in) * out, 0.f);
    l.bias.assign(out, 0.f);
    return l;
  };
  auto norm = [](int n) {
    return Norm{std::vector<float>(n, 0.f), std::vector<float>(n, 0.f)};
  };
  in_norm_ = norm(o.obs_dim);
  int prev = o.obs_dim;
  for (int64_t h : o.hidden) {
    body_.push_back(linear(prev, static_cast<int>(h)));
    body_norm_.push_back(norm(static_cast<int>(h)));
    prev = static_cast<int>(h);
  }
  vel_ = linear(prev, kVelDim);
  pair_ = linear(prev, o.num_gus);
  power_ = linear(prev, kNumOptions);
  bw_ = linear(prev, kNumOptions);
  if (o.pair_shared) pair_gu_ = linear(o.gu_stride, 1);
  if (o.vel_pool) {
    vel_pool_score_ = linear(o.gu_stride, 1);
    vel_pool_ = linear(o.gu_stride, kVelDim);
  }
  if (o.gu_set > 0) {
    gu_set_ = linear(o.gu_stride, o.gu_set);
    gu_set_out_ = linear(o.gu_set, kGuSetOut);
  }
  log_std_.assign(kVelDim, 0.f);
  if (!o.residual.empty()) {
    std::unique_ptr<env::Policy> base;
    if (env::MakeResidualBase(o.residual, &base).ok())
      residual_base_ = std::move(base);
  }
}

template <typename Self, typename F>
void PolicyNet::ForEachParam(Self& self, F&& f) {
  bool go = true;
  auto add = [&](const std::string& name, std::vector<int64_t> shape,
                 auto& data) {
    if (go) go = f(name, shape, data);
  };
  auto add_linear = [&](const std::string& name, auto& l) {
    add(name + ".weight", {l.out, l.in}, l.weight);
    add(name + ".bias", {l.out}, l.bias);
  };
  auto add_norm = [&](const std::string& name, auto& n) {
    const int64_t d = static_cast<int64_t>(n.weight.size());
    add(name + ".weight", {d}, n.weight);
    add(name + ".bias", {d}, n.bias);
  };
  add("log_std", {kVelDim}, self.log_std_);
  add_norm("in_norm", self.in_norm_);
  for (size_t i = 0; i < self.body_.size(); ++i) {
    add_linear("body." + std::to_string(3 * i), self.body_[i]);
    add_norm("body." + std::to_string(3 * i + 2), self.body_norm_[i]);
  }
  add_linear("vel", self.vel_);
  add_linear("pair", self.pair_);
  add_linear("power", self.power_);
  add_linear("bw", self.bw_);
  if (self.options_.pair_shared) add_linear("pair_gu", self.pair_gu_);
  if (self.options_.vel_pool) {
    add_linear("vel_pool_score", self.vel_pool_score_);
    add_linear("vel_pool", self.vel_pool_);
  }
  if (self.options_.gu_set > 0) {
    add_linear("gu_set", self.gu_set_);
    add_linear("gu_set_out", self.gu_set_out_);
  }
}

std::vector<PolicyNet::ParamView> PolicyNet::Parameters() const {
  std::vector<ParamView> out;
  ForEachParam(*this,
               [&](const std::string& name, const std::vector<int64_t>& shape,
                   const std::vector<float>& data) {
                 out.push_back({name, shape, data.data(), data.size()});
                 return true;
               });
  return out;
}

Status PolicyNet::Set(const std::string& name,
                      const std::vector<int64_t>& shape, const float* data) {
  Status status =
      Status::InvalidArgument("weights: unknown tensor '" + name + "'");
  ForEachParam(*this,
               [&](const std::string& n, const std::vector<int64_t>& want,
                   std::vector<float>& dst) {
                 if (n != name) return true;
                 if (want != shape) {
                   status = Status::InvalidArgument("weights: tensor '" + name +
                                                    "' has the wrong shape");
                 } else {
                   std::copy_n(data, dst.size(), dst.begin());
                   status = Status::Ok();
                 }
                 return false;
               });
  return status;
}

void PolicyNet::Forward(const float* obs, int K, PolicyHeads* out) const {
  int widest = options_.obs_dim;
  for (int64_t h : options_.hidden)
    widest = std::max(widest, static_cast<int>(h));
  const size_t cap = static_cast<size_t>(K) * widest;
  std::vector<float>& buf_a = ThreadBuffer<float, kActivationA>(cap);
  std::vector<float>& buf_b = ThreadBuffer<float, kActivationB>(cap);
  MapRow x(buf_a.data(), K, options_.obs_dim);
  x = MapConstRow(obs, K, options_.obs_dim);
  LayerNorm(in_norm_.weight, in_norm_.bias, &x);
  float *cur = buf_a.data(), *next = buf_b.data();
  for (size_t i = 0; i < body_.size(); ++i) {
    const Linear& l = body_[i];
    MapRow in(cur, K, l.in), y(next, K, l.out);
    Affine(l.weight, l.bias, l.in, l.out, in, &y);
    y = y.cwiseMax(0.f);
    LayerNorm(body_norm_[i].weight, body_norm_[i].bias, &y);
    std::swap(cur, next);
  }
  const int last = body_.empty() ? options_.obs_dim : body_.back().out;
  const MapRow feat(cur, K, last);
  out->K = K;
  auto head = [&](const Linear& l, std::vector<float>* dst) {
    dst->resize(static_cast<size_t>(K) * l.out);
    MapRow y(dst->data(), K, l.out);
    Affine(l.weight, l.bias, l.in, l.out, feat, &y);
  };
  head(vel_, &out->vel_mean);
  if (options_.vel_pool) {
    const int N = options_.num_gus, S = options_.gu_stride;
    std::vector<float>& score =
        ThreadBuffer<float, kPoolScores>(static_cast<size_t>(N + S));
    float* pooled = score.data() + N;
    for (int k = 0; k < K; ++k) {
      const float* g =
          obs + static_cast<size_t>(k) * options_.obs_dim + options_.gu_base;
      float mx = -std::numeric_limits<float>::infinity();
      for (int n = 0; n < N; ++n) {
        score[n] = GuScore(vel_pool_score_.weight, vel_pool_score_.bias[0],
                           g + n * S, S);
        mx = std::max(mx, score[n]);
      }
      float z = 0;
      for (int n = 0; n < N; ++n) z += score[n] = std::exp(score[n] - mx);
      std::fill_n(pooled, S, 0.f);
      for (int n = 0; n < N; ++n) {
        const float w = score[n] / z;
        for (int i = 0; i < S; ++i) pooled[i] += w * g[n * S + i];
      }
      float* vel = &out->vel_mean[static_cast<size_t>(k) * kVelDim];
      for (int j = 0; j < kVelDim; ++j) {
        float v = vel_pool_.bias[j];
        for (int i = 0; i < S; ++i)
          v += vel_pool_.weight[j * S + i] * pooled[i];
        vel[j] += v;
      }
    }
  }
  head(pair_, &out->pair_logits);
  if (options_.pair_shared) {
    const int N = options_.num_gus, S = options_.gu_stride;
    for (int k = 0; k < K; ++k) {
      const float* g =
          obs + static_cast<size_t>(k) * options_.obs_dim + options_.gu_base;
      float* logit = &out->pair_logits[static_cast<size_t>(k) * N];
      for (int n = 0; n < N; ++n, g += S)
        logit[n] += GuScore(pair_gu_.weight, pair_gu_.bias[0], g, S);
    }
  }
  head(power_, &out->power_logits);
  head(bw_, &out->bw_logits);
  if (options_.gu_set > 0) AddGuSet(obs, K, out);
  out->log_std = log_std_;
}

void PolicyNet::AddGuSet(const float* obs, int K, PolicyHeads* out) const {
  const int N = options_.num_gus, S = options_.gu_stride, H = options_.gu_set;
  std::vector<float>& buf =
      ThreadBuffer<float, kGuSet>(static_cast<size_t>(N) * H + H);
  MapRow hidden(buf.data(), N, H);
  float* pooled = buf.data() + static_cast<size_t>(N) * H;
  for (int k = 0; k < K; ++k) {
    const float* g =
        obs + static_cast<size_t>(k) * options_.obs_dim + options_.gu_base;
    Affine(gu_set_.weight, gu_set_.bias, S, H, MapConstRow(g, N, S), &hidden);
    for (int j = 0; j < H; ++j) {
      float sum = 0;
      for (int n = 0; n < N; ++n) sum += std::max(hidden(n, j), 0.f);
      pooled[j] = sum / static_cast<float>(N);
    }
    float term[kGuSetOut];
    for (int o = 0; o < kGuSetOut; ++o) {
      float v = gu_set_out_.bias[o];
      for (int j = 0; j < H; ++j)
        v += gu_set_out_.weight[o * H + j] * pooled[j];
      term[o] = v;
    }
    float* vel = &out->vel_mean[static_cast<size_t>(k) * kVelDim];
    float* power = &out->power_logits[static_cast<size_t>(k) * kNumOptions];
    float* bw = &out->bw_logits[static_cast<size_t>(k) * kNumOptions];
    for (int j = 0; j < kVelDim; ++j) vel[j] += term[j];
    for (int j = 0; j < kNumOptions; ++j) {
      power[j] += term[kVelDim + j];
      bw[j] += term[kVelDim + kNumOptions + j];
    }
  }
}

double PairingLogProbRow(const float* logits, const uint8_t* allowed,
                         const uint8_t* x, int N, int lo, int hi) {
  // numer: log prod_n p^x (1 - p)^(1 - x) over the allowed GUs; dp[k]: the
  // probability that k of the GUs seen so far are taken.
  double numer = 0;
  std::vector<double>& dp =
      ThreadBuffer<double, kPairingDp>(static_cast<size_t>(N) + 1);
  std::fill_n(dp.begin(), N + 1, 0.0);
  dp[0] = 1.0;
  for (int n = 0; n < N; ++n) {
    if (!allowed[n]) continue;
    const double l = logits[n];
    // log sigmoid(l) and log sigmoid(-l), stable for large |l|.
    const double lp1 = -std::log1p(std::exp(-std::abs(l))) + std::min(l, 0.0);
    const double lp0 = lp1 - l;
    numer += x[n] ? lp1 : lp0;
    const double p = std::exp(lp1);
    for (int k = n + 1; k > 0; --k) dp[k] = dp[k] * (1 - p) + dp[k - 1] * p;
    dp[0] *= 1 - p;
  }
  double z = 0;
  for (int k = std::max(lo, 0); k <= std::min(hi, N); ++k) z += dp[k];
  return numer - std::log(z);
}

float JointLogProbRow(const PolicyHeads& h, int k, int N, const float* vel,
                      const uint8_t* pairing, const uint8_t* allowed, int lo,
                      int hi, int power, int bandwidth) {
  float lv = 0;
  for (int i = 0; i < kVelDim; ++i) {
    const float s = h.log_std[i];
    const float z = (vel[i] - h.vel_mean[kVelDim * k + i]) / std::exp(s);
    lv += -0.5f * z * z - s - static_cast<float>(kLogSqrt2Pi);
  }
  const float lp = static_cast<float>(PairingLogProbRow(
      &h.pair_logits[static_cast<size_t>(k) * N], allowed, pairing, N, lo, hi));
  const float lw =
      LogSoftmaxAt(&h.power_logits[kNumOptions * k], kNumOptions, power);
  const float lb =
      LogSoftmaxAt(&h.bw_logits[kNumOptions * k], kNumOptions, bandwidth);
  return lv + lp + lw + lb;
}

void SamplePairing(const double* p, const uint8_t* allowed, int N, int lo,
                   int hi, const double* u, uint8_t* out) {
  // suffix[n][k] = P(k of the allowed GUs in n..N-1 are taken).
  const size_t cells = static_cast<size_t>(N + 1) * (N + 1);
  std::vector<double>& suffix = ThreadBuffer<double, kPairingDp>(cells);
  std::fill_n(suffix.begin(), cells, 0.0);
  auto S = [&](int n, int k) -> double& {
    return suffix[static_cast<size_t>(n) * (N + 1) + k];
  };
  S(N, 0) = 1.0;
  for (int n = N - 1; n >= 0; --n) {
    double pn = allowed[n] ? p[n] : 0.0;
    for (int k = 0; k <= N - n; ++k) {
      double v = S(n + 1, k) * (1 - pn);
      if (k > 0) v += S(n + 1, k - 1) * pn;
      S(n, k) = v;
    }
  }
  auto window_mass = [&](int n, int kmin, int kmax) {
    double s = 0;
    if (kmin < 0) kmin = 0;
    for (int k = kmin; k <= kmax && k <= N - n; ++k) s += S(n, k);
    return s;
  };
  int c = 0;
  for (int n = 0; n < N; ++n) {
    out[n] = 0;
    if (!allowed[n]) continue;
    // Mass of completions in the window given x_n = 1 / x_n = 0.
    double w1 = p[n] * window_mass(n + 1, lo - c - 1, hi - c - 1);
    double w0 = (1 - p[n]) * window_mass(n + 1, lo - c, hi - c);
    double tot = w0 + w1;
    bool take;
    if (!(tot > 0)) {
      // Only reachable through underflow: follow the feasible branch.
      take = window_mass(n + 1, lo - c, hi - c) <= 0;
    } else {
      take = u[n] * tot < w1;
    }
    if (take) {
      out[n] = 1;
      ++c;
    }
  }
}

}  // namespace gamatr::rl
