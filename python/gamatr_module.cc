// _gamatr: the environment model (lib/env) as a Python extension module.
//
// Env wraps one BatchEnv of K envs and keeps the sequential turn structure
// of SPEC section 2 visible: per step, for each order position k, the agents
// due at k (one per env) read their masks and observations and submit their
// actions; advance() then ends the step in every env. Observations, masks,
// rewards and done flags are numpy views of buffers allocated once at
// construction (no copy per step). The view of position k's observations or
// masks is rewritten when position k is observed again (the next step); the
// rewards and dones views at the next advance(). Every view keeps the Env
// alive.
//
// Errors: bad keywords and values raise ValueError naming the field; a call
// out of turn raises RuntimeError. The Python package (gamatr/__init__.py)
// adds make(), the spaces, eval() and the AEC wrapper.
// Thread safety: one Env must not be used from two threads at once.
// observe() and advance() release the GIL while they step the envs, so
// distinct Envs may step in parallel threads.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/env.h"
#include "env/eval_case.h"
#include "env/pairing.h"
#include "env/params.h"
#include "env/policies.h"
#include "rl/actor_shape.h"
#include "rl/net_rollout.h"
#include "rl/policy.h"
#include "rl/policy_weights.h"

namespace py = pybind11;
namespace genv = gamatr::env;
namespace grl = gamatr::rl;
using gamatr::Status;

namespace {

// InvalidArgument -> ValueError, anything else -> RuntimeError.
void Raise(const Status& s) {
  if (s.ok()) return;
  if (s.code() == Status::Code::kInvalidArgument)
    throw py::value_error(s.message());
  throw std::runtime_error(s.message());
}

// A keyword's value in the text form ApplyOverride parses.
std::string ParamText(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return py::str(v).cast<std::string>();
  if (py::isinstance<py::float_>(v)) {
    return py::repr(v).cast<std::string>();
  }
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  throw py::value_error(key + ": must be a number, bool or string (got " +
                        py::str(py::type::of(v)).cast<std::string>() + ")");
}

// A numpy array over `data` with `owner` as its base (the owner stays alive
// while the view does).
template <typename T>
py::array_t<T> View(T* data, std::vector<py::ssize_t> shape,
                    const py::object& owner) {
  return py::array_t<T>(shape, data, owner);
}

class Env {
 public:
  Env(const std::string& scenario, int num_envs, uint64_t seed,
      const py::dict& params) {
    std::map<std::string, std::string> kv;
    for (const auto& item : params) {
      const std::string key = py::str(item.first).cast<std::string>();
      kv[key] = ParamText(key, item.second);
    }
    if (num_envs < 1 || num_envs > (1 << 20)) {
      throw py::value_error("num_envs: must be in [1, 1048576] (got " +
                            std::to_string(num_envs) + ")");
    }
    genv::BatchEnv::Options o;
    Raise(genv::MakeParams(scenario, kv, &o.params));
    o.seed = seed;
    o.num_envs = num_envs;
    Raise(genv::BatchEnv::Create(o, &env_));
    options_ = o;
    K_ = num_envs;
    M_ = o.params.M;
    N_ = o.params.N;
    D_ = env_->layout().dim;
    order_.assign(static_cast<size_t>(K_) * M_, 0);
    obs_.assign(static_cast<size_t>(M_) * K_ * D_, 0.f);
    allowed_.assign(static_cast<size_t>(M_) * K_ * N_, 0);
    min_count_.assign(static_cast<size_t>(M_) * K_, 0);
    max_count_.assign(static_cast<size_t>(M_) * K_, 0);
    mask_ready_.assign(M_, false);
    actions_.assign(static_cast<size_t>(K_) * M_, genv::AgentAction{});
    rewards_.assign(static_cast<size_t>(K_) * M_, 0.0);
    dones_.reset(new bool[K_]());
    next_episode_.assign(K_, 0);
    episodes_.assign(K_, 0);
    steps_.assign(K_, 0);
  }

  int num_envs() const { return K_; }
  int num_agents() const { return M_; }
  int num_gus() const { return N_; }
  int obs_dim() const { return D_; }
  uint64_t seed() const { return env_->seed(); }
  std::string describe() const { return genv::DescribeParams(env_->params()); }
  const genv::BatchEnv& batch() const { return *env_; }

  // With a seed: the env starts again as if built with that seed (every
  // env's episode 0; env e's draws from (seed, e, episode, ...)), so the
  // same seed gives the same episodes bit for bit. Takes no env list: the
  // seed is the batch's.
  void Reseed(uint64_t seed) {
    options_.seed = seed;
    Raise(genv::BatchEnv::Create(options_, &env_));
    started_ = false;
    std::fill(next_episode_.begin(), next_episode_.end(), 0u);
    std::fill(episodes_.begin(), episodes_.end(), 0);
    std::fill(steps_.begin(), steps_.end(), 0);
    std::fill(dones_.get(), dones_.get() + K_, false);
    Reset({});
  }

  // Starts the next episode (0 for the first call) in the envs `which`
  // (all if empty).
  void Reset(const std::vector<int>& which) {
    std::vector<int> envs = which;
    if (envs.empty()) {
      for (int e = 0; e < K_; ++e) envs.push_back(e);
    }
    for (int e : envs) CheckEnv(e);
    if (!started_) {
      // Every env starts in episode 0 (BatchEnv::Create): the ones not
      // reset now play it, and their next reset starts episode 1.
      std::fill(next_episode_.begin(), next_episode_.end(), 1u);
      for (int e : envs) next_episode_[e] = 0;
    }
    for (int e : envs) {
      env_->Reset(e, next_episode_[e]++);
      dones_[e] = false;
    }
    std::fill(mask_ready_.begin(), mask_ready_.end(), false);
    started_ = true;
  }

  py::array_t<int32_t> Order(const py::object& self) {
    CheckStarted();
    for (int e = 0; e < K_; ++e) {
      for (int k = 0; k < M_; ++k) order_[e * M_ + k] = env_->Order(e)[k];
    }
    return View(order_.data(), {K_, M_}, self);
  }

  py::dict Mask(const py::object& self, const py::object& agents) {
    const int k = Turn(agents, "mask");
    FillMasks(k);
    py::dict d;
    d["allowed"] =
        View(&allowed_[static_cast<size_t>(k) * K_ * N_], {K_, N_}, self);
    d["min_count"] = View(&min_count_[k * K_], {K_}, self);
    d["max_count"] = View(&max_count_[k * K_], {K_}, self);
    return d;
  }

  py::array_t<float> Observe(const py::object& self, const py::object& agents) {
    const int k = Turn(agents, "observe");
    float* base = &obs_[static_cast<size_t>(k) * K_ * D_];
    {
      py::gil_scoped_release free_gil;  // touches no Python object
      for (int e = 0; e < K_; ++e)
        env_->Observe(e, agent_of_[e], base + static_cast<size_t>(e) * D_);
    }
    return View(base, {K_, D_}, self);
  }

  void Submit(const py::object& agents, const py::object& pairing_obj,
              const py::object& velocity_obj, const py::object& power_obj,
              const py::object& bandwidth_obj) {
    const int k = Turn(agents, "submit");
    auto pairing = Array<uint8_t>(pairing_obj, "pairing", {K_, N_});
    auto velocity = Array<double>(velocity_obj, "velocity", {K_, 3});
    auto power = Array<int64_t>(power_obj, "power_option", {K_});
    auto bandwidth = Array<int64_t>(bandwidth_obj, "bandwidth_option", {K_});
    auto pr = pairing.unchecked<2>();
    auto vr = velocity.unchecked<2>();
    auto wr = power.unchecked<1>();
    auto br = bandwidth.unchecked<1>();
    // Everything is checked before any env changes, against the masks of
    // position k (computed here unless mask() did at this turn).
    if (!mask_ready_[k]) FillMasks(k);
    for (int e = 0; e < K_; ++e) {
      auto where = [e] { return " (env " + std::to_string(e) + ")"; };
      for (int n = 0; n < N_; ++n) {
        if (pr(e, n) > 1)
          throw py::value_error("pairing: entries must be 0 or 1" + where());
      }
      genv::PairingMask m;
      m.allowed = &allowed_[(static_cast<size_t>(k) * K_ + e) * N_];
      m.min_count = min_count_[k * K_ + e];
      m.max_count = max_count_[k * K_ + e];
      m.num_free = 0;
      for (int n = 0; n < N_; ++n) m.num_free += m.allowed[n];
      // The mask's constraints; CheckPairing only words the error.
      const uint8_t* pick = pairing.data(e, 0);
      int count = 0, outside = 0;
      for (int n = 0; n < N_; ++n) {
        count += pick[n];
        outside |= pick[n] & (m.allowed[n] ^ 1);
      }
      if (outside || count < m.min_count || count > m.max_count) {
        Status s = genv::CheckPairing(pick, N_, m);
        throw py::value_error(s.message() + where());
      }
      for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(vr(e, i)))
          throw py::value_error("velocity: must be finite" + where());
      }
      for (auto [name, v] :
           {std::pair<const char*, int64_t>{"power_option", wr(e)},
            {"bandwidth_option", br(e)}}) {
        if (v < 1 || v > genv::kNumAllocOptions) {
          throw py::value_error(std::string(name) + ": must be 1-4 (got " +
                                std::to_string(v) + ")" + where());
        }
      }
    }
    mask_ready_[k] = false;
    for (int e = 0; e < K_; ++e) {
      Raise(env_->SubmitPairing(e, agent_of_[e], pairing.data(e, 0)));
      genv::AgentAction& a = actions_[static_cast<size_t>(e) * M_ + k];
      a.agent = agent_of_[e];
      for (int i = 0; i < 3; ++i) a.velocity[i] = vr(e, i);
      a.power_option = static_cast<int>(wr(e));
      a.bandwidth_option = static_cast<int>(br(e));
    }
  }

  // Every agent's observation now, [K, M, D] (a copy): the parallel API's
  // view at the start of a step.
  py::array_t<float> ObserveAll() const {
    CheckStarted();
    py::array_t<float> out({K_, M_, D_});
    float* base = out.mutable_data();
    {
      py::gil_scoped_release free_gil;
      for (int e = 0; e < K_; ++e)
        for (int m = 0; m < M_; ++m)
          env_->Observe(e, m, base + (static_cast<size_t>(e) * M_ + m) * D_);
    }
    return out;
  }

  // Every agent's pairing mask as if no agent had acted yet in this step
  // (copies): {"allowed": [K, M, N], "min_count", "max_count": [K, M]}.
  py::dict MasksAtStart() const {
    CheckStarted();
    py::array_t<uint8_t> allowed({K_, M_, N_});
    py::array_t<int32_t> lo({K_, M_}), hi({K_, M_});
    auto l = lo.mutable_unchecked<2>();
    auto h = hi.mutable_unchecked<2>();
    const std::vector<uint8_t> none(N_, 0);
    for (int e = 0; e < K_; ++e) {
      for (int m = 0; m < M_; ++m) {
        genv::PairingMask mk;
        mk.allowed = allowed.mutable_data(e, m, 0);
        Raise(genv::ComputePairingMask(none.data(), N_,
                                       env_->OrderPosition(e, m), M_, &mk));
        l(e, m) = mk.min_count;
        h(e, m) = mk.max_count;
      }
    }
    py::dict d;
    d["allowed"] = allowed;
    d["min_count"] = lo;
    d["max_count"] = hi;
    return d;
  }

  // `pairing` repaired against the masks of `agents` at this turn (the
  // rule of python/gamatr/__init__.py Env.repair): GUs the mask does not
  // allow are dropped; below min_count the allowed GUs not taken are added,
  // nearest to the agent's UAV first; above max_count the GUs taken are
  // dropped, farthest first (distances in the horizontal plane; a tie goes
  // to the lower GU index). Returns (pairing [K, N] uint8, a new array;
  // repaired [K] bool: whether env e's pairing changed).
  py::tuple Repair(const py::object& agents, const py::object& pairing_obj) {
    const int k = Turn(agents, "repair");
    auto pairing = Array<uint8_t>(pairing_obj, "pairing", {K_, N_});
    if (!mask_ready_[k]) FillMasks(k);
    py::array_t<uint8_t> out({K_, N_});
    py::array_t<bool> changed(K_);
    auto w = out.mutable_unchecked<2>();
    auto c = changed.mutable_unchecked<1>();
    std::vector<std::pair<double, int>> by_dist(N_);
    for (int e = 0; e < K_; ++e) {
      const uint8_t* allowed =
          &allowed_[(static_cast<size_t>(k) * K_ + e) * N_];
      const int lo = min_count_[k * K_ + e], hi = max_count_[k * K_ + e];
      const uint8_t* pick = pairing.data(e, 0);
      int count = 0;
      for (int n = 0; n < N_; ++n) {
        if (pick[n] > 1)
          throw py::value_error("pairing: entries must be 0 or 1 (env " +
                                std::to_string(e) + ")");
        w(e, n) = pick[n] & allowed[n];
        count += w(e, n);
      }
      if (count < lo || count > hi) {
        const double* uav = env_->UavPos(e, agent_of_[e]);
        for (int n = 0; n < N_; ++n) {
          const double dx = env_->GuX(e)[n] - uav[0];
          const double dy = env_->GuY(e)[n] - uav[1];
          by_dist[n] = {dx * dx + dy * dy, n};
        }
        std::sort(by_dist.begin(), by_dist.end());
        for (int i = 0; i < N_ && count < lo; ++i) {
          const int n = by_dist[i].second;
          if (allowed[n] && !w(e, n)) w(e, n) = 1, ++count;
        }
        for (int i = N_ - 1; i >= 0 && count > hi; --i) {
          // Farthest first; among equals the higher index goes first.
          const int n = by_dist[i].second;
          if (w(e, n)) w(e, n) = 0, --count;
        }
        if (count < lo) {
          throw py::value_error("pairing: env " + std::to_string(e) +
                                " allows fewer GUs than min_count");
        }
      }
      bool diff = false;
      for (int n = 0; n < N_; ++n) diff |= w(e, n) != pick[n];
      c(e) = diff;
    }
    return py::make_tuple(out, changed);
  }

  py::tuple Advance(const py::object& self) {
    CheckStarted();
    for (int e = 0; e < K_; ++e) {
      if (env_->NextAgent(e) >= 0) {
        throw std::runtime_error(
            "advance: env " + std::to_string(e) + " waits for agent " +
            std::to_string(env_->NextAgent(e)) + "'s submit");
      }
      if (env_->Done(e)) {
        throw std::runtime_error("advance: env " + std::to_string(e) +
                                 " has ended its episode; reset() it first");
      }
    }
    std::fill(mask_ready_.begin(), mask_ready_.end(), false);
    Status status;
    {
      py::gil_scoped_release free_gil;  // touches no Python object
      for (int e = 0; e < K_ && status.ok(); ++e) {
        status = env_->Advance(e, &actions_[static_cast<size_t>(e) * M_], M_);
        for (int m = 0; m < M_; ++m) {
          rewards_[static_cast<size_t>(e) * M_ + m] =
              env_->LastStep(e, m).reward;
        }
        dones_[e] = env_->Done(e);
      }
    }
    Raise(status);
    return py::make_tuple(View(rewards_.data(), {K_, M_}, self),
                          View(dones_.get(), {K_}, self));
  }

  py::array_t<uint32_t> Episodes() {
    for (int e = 0; e < K_; ++e) episodes_[e] = env_->episode(e);
    return py::array_t<uint32_t>(K_, episodes_.data());  // a copy
  }
  py::array_t<int32_t> Steps() {
    for (int e = 0; e < K_; ++e) steps_[e] = env_->step(e);
    return py::array_t<int32_t>(K_, steps_.data());
  }
  py::array_t<double> UavPositions() const {
    py::array_t<double> out({K_, M_, 3});
    auto w = out.mutable_unchecked<3>();
    for (int e = 0; e < K_; ++e)
      for (int m = 0; m < M_; ++m)
        for (int i = 0; i < 3; ++i) w(e, m, i) = env_->UavPos(e, m)[i];
    return out;
  }
  py::array_t<double> GuPositions() const {
    py::array_t<double> out({K_, N_, 2});
    auto w = out.mutable_unchecked<3>();
    for (int e = 0; e < K_; ++e)
      for (int n = 0; n < N_; ++n) {
        w(e, n, 0) = env_->GuX(e)[n];
        w(e, n, 1) = env_->GuY(e)[n];
      }
    return out;
  }
  // [K, N] int32: the UAV (0-based) each GU was paired with at the last
  // advance, -1 if none (a copy).
  py::array_t<int32_t> LastPairing() const {
    py::array_t<int32_t> out({K_, N_});
    auto w = out.mutable_unchecked<2>();
    for (int e = 0; e < K_; ++e) {
      for (int n = 0; n < N_; ++n) {
        w(e, n) = -1;
        for (int m = 0; m < M_; ++m)
          if (env_->LastPairing(e, m)[n]) w(e, n) = m;
      }
    }
    return out;
  }
  py::array_t<double> LastRates() const {
    py::array_t<double> out({K_, N_});
    auto w = out.mutable_unchecked<2>();
    for (int e = 0; e < K_; ++e)
      for (int n = 0; n < N_; ++n) w(e, n) = env_->LastGuRates(e)[n];
    return out;
  }

  // The agents due now (set by Turn), one per env.
  const std::vector<int>& agents_due() const { return agent_of_; }
  // Resolves `agents` (an int or K ints) to agent_of_ and checks that each
  // is next in its env; returns their common order position.
  int Turn(const py::object& agents, const char* what) {
    CheckStarted();
    agent_of_.assign(K_, 0);
    if (py::isinstance<py::int_>(agents)) {
      agent_of_.assign(K_, agents.cast<int>());
    } else {
      auto a = Array<int64_t>(agents, "agents", {K_});
      for (int e = 0; e < K_; ++e) agent_of_[e] = static_cast<int>(a.at(e));
    }
    int k = -1;
    for (int e = 0; e < K_; ++e) {
      const int agent = agent_of_[e];
      if (agent < 0 || agent >= M_) {
        throw py::value_error("agents: " + std::to_string(agent) +
                              " out of range [0, " + std::to_string(M_) +
                              ") (env " + std::to_string(e) + ")");
      }
      if (env_->Done(e)) {
        throw std::runtime_error(std::string(what) + ": env " +
                                 std::to_string(e) +
                                 " has ended its episode; reset() it first");
      }
      if (env_->NextAgent(e) != agent) {
        throw std::runtime_error(
            std::string(what) + ": agent " + std::to_string(agent) +
            " is not next in env " + std::to_string(e) +
            " (next: " + std::to_string(env_->NextAgent(e)) + ")");
      }
      const int pos = env_->OrderPosition(e, agent);
      if (k >= 0 && pos != k) {
        throw std::runtime_error(std::string(what) +
                                 ": the envs are at different order positions "
                                 "(step them together)");
      }
      k = pos;
    }
    return k;
  }

 private:
  // The masks of the agents due (agent_of_) at order position k.
  void FillMasks(int k) {
    for (int e = 0; e < K_; ++e) {
      genv::PairingMask m;
      m.allowed = &allowed_[(static_cast<size_t>(k) * K_ + e) * N_];
      Raise(env_->Mask(e, agent_of_[e], &m));
      min_count_[k * K_ + e] = m.min_count;
      max_count_[k * K_ + e] = m.max_count;
    }
    mask_ready_[k] = true;
  }
  void CheckStarted() const {
    if (!started_) throw std::runtime_error("call reset() before stepping");
  }
  void CheckEnv(int e) const {
    if (e < 0 || e >= K_) {
      throw py::value_error("envs: " + std::to_string(e) +
                            " out of range [0, " + std::to_string(K_) + ")");
    }
  }
  // `obj` as a C-contiguous array of T with `shape`; ValueError naming
  // `field` otherwise. Integer fields reject fractional values.
  template <typename T>
  py::array_t<T, py::array::c_style> Array(const py::object& obj,
                                           const std::string& field,
                                           std::vector<py::ssize_t> shape) {
    py::array arr = py::array::ensure(obj);
    if (!arr) throw py::value_error(field + ": not an array");
    if (std::is_integral<T>::value && arr.dtype().kind() == 'f') {
      throw py::value_error(field + ": must be integers (got " +
                            py::str(arr.dtype()).cast<std::string>() + ")");
    }
    if (arr.dtype().kind() == 'b' || arr.dtype().kind() == 'u' ||
        arr.dtype().kind() == 'i' || arr.dtype().kind() == 'f') {
      if (arr.ndim() == static_cast<py::ssize_t>(shape.size())) {
        bool same = true;
        for (size_t i = 0; i < shape.size(); ++i)
          same &= arr.shape(static_cast<py::ssize_t>(i)) == shape[i];
        if (same) {
          if (std::is_same<T, uint8_t>::value && arr.dtype().kind() == 'i') {
            // Negative pairing entries would wrap to 255: reject them here.
            auto as64 =
                py::array_t<int64_t, py::array::c_style | py::array::forcecast>(
                    arr);
            for (py::ssize_t i = 0; i < as64.size(); ++i) {
              if (as64.data()[i] < 0)
                throw py::value_error(field + ": entries must be 0 or 1");
            }
          }
          return py::array_t<T, py::array::c_style | py::array::forcecast>(arr);
        }
      }
    } else {
      throw py::value_error(field + ": must be numeric (got " +
                            py::str(arr.dtype()).cast<std::string>() + ")");
    }
    std::string want = "(";
    for (size_t i = 0; i < shape.size(); ++i)
      want += std::to_string(shape[i]) + (i + 1 < shape.size() ? ", " : "");
    want += shape.size() == 1 ? ",)" : ")";
    std::string got = "(";
    for (py::ssize_t i = 0; i < arr.ndim(); ++i)
      got += std::to_string(arr.shape(i)) + (i + 1 < arr.ndim() ? ", " : "");
    got += arr.ndim() == 1 ? ",)" : ")";
    throw py::value_error(field + ": shape must be " + want + " (got " + got +
                          ")");
  }

  genv::BatchEnv::Options options_;  // what env_ was built from
  std::unique_ptr<genv::BatchEnv> env_;
  int K_ = 0, M_ = 0, N_ = 0, D_ = 0;
  bool started_ = false;
  std::vector<int> agent_of_;                   // K: the agents due now
  std::vector<int32_t> order_;                  // K x M
  std::vector<float> obs_;                      // M (position) x K x D
  std::vector<uint8_t> allowed_;                // M (position) x K x N
  std::vector<int32_t> min_count_, max_count_;  // M (position) x K
  // mask_ready_[k]: the masks of position k are those of this turn (set by
  // Mask, cleared by Submit, Advance and Reset).
  std::vector<bool> mask_ready_;
  std::vector<genv::AgentAction> actions_;  // K x M (position)
  std::vector<double> rewards_;             // K x M (agent)
  std::unique_ptr<bool[]> dones_;           // K (numpy bool: one byte)
  std::vector<uint32_t> next_episode_;      // K
  std::vector<uint32_t> episodes_;          // K
  std::vector<int32_t> steps_;              // K
};

}  // namespace

namespace {

// A built-in policy (env/policies.h) acting for the agents due in every env.
// The actions of K envs as Env.submit takes them (new arrays).
struct ActionArrays {
  ActionArrays(int K, int N)
      : pairing({K, N}), velocity({K, 3}), power(K), bandwidth(K) {}
  py::dict Dict() const {
    py::dict d;
    d["pairing"] = pairing;
    d["velocity"] = velocity;
    d["power_option"] = power;
    d["bandwidth_option"] = bandwidth;
    return d;
  }
  py::array_t<uint8_t> pairing;
  py::array_t<double> velocity;
  py::array_t<int32_t> power, bandwidth;
};

class BuiltinPolicy {
 public:
  explicit BuiltinPolicy(const std::string& name) : name_(name) {
    Raise(genv::MakeBuiltinPolicy(name, &policy_));
  }
  const std::string& name() const { return name_; }

  // The actions of `agents` (as Env.submit takes them), new arrays.
  py::dict Act(Env& env, const py::object& agents) const {
    env.Turn(agents, "act");
    const genv::BatchEnv& b = env.batch();
    const int K = env.num_envs(), N = env.num_gus();
    ActionArrays out(K, N);
    auto pw = out.pairing.mutable_unchecked<2>();
    auto vw = out.velocity.mutable_unchecked<2>();
    auto ww = out.power.mutable_unchecked<1>();
    auto bw = out.bandwidth.mutable_unchecked<1>();
    std::vector<uint8_t> allowed(N), pick(N);
    for (int e = 0; e < K; ++e) {
      const int agent = env.agents_due()[e];
      genv::PairingMask m;
      m.allowed = allowed.data();
      Raise(b.Mask(e, agent, &m));
      genv::AgentAction a;
      policy_->Decide(b, e, agent, m, pick.data(), &a);
      for (int n = 0; n < N; ++n) pw(e, n) = pick[n];
      for (int i = 0; i < 3; ++i) vw(e, i) = a.velocity[i];
      ww(e) = a.power_option;
      bw(e) = a.bandwidth_option;
    }
    return out.Dict();
  }

 private:
  std::string name_;
  std::unique_ptr<genv::Policy> policy_;
};

// A trained policy from a checkpoint's policy file (rl/policy_weights.h):
// every agent's actor as the sims run it (rl::PolicyNet, no LibTorch).
class TrainedPolicy {
 public:
  explicit TrainedPolicy(const std::string& path) : path_(path) {
    Raise(grl::ReadPolicyFile(path, &file_));
  }
  int num_agents() const { return static_cast<int>(file_.num_agents()); }
  const std::string& algo() const { return file_.algo(); }
  int64_t iteration() const { return file_.iteration(); }
  int64_t version() const { return file_.version(); }

  // The nets for envs of `params` (their shape checked against the file).
  const std::vector<grl::PolicyNet>& Nets(const genv::EnvParams& params) {
    if (params.M != num_agents() ||
        params.N != static_cast<int>(file_.num_gus())) {
      throw py::value_error(path_ + ": a policy of " +
                            std::to_string(num_agents()) + " UAVs and " +
                            std::to_string(file_.num_gus()) +
                            " GUs; the env has " + std::to_string(params.M) +
                            " and " + std::to_string(params.N));
    }
    const genv::ObsLayout layout = genv::MakeObsLayout(params);
    if (layout.dim != static_cast<int>(file_.obs_dim())) {
      throw py::value_error(
          path_ + ": observations of " + std::to_string(file_.obs_dim()) +
          " values; the env's have " + std::to_string(layout.dim));
    }
    if (nets_.empty()) {
      grl::PolicyNetOptions no;
      Raise(grl::ActorNetOptions(file_.actor(), layout, &no));
      for (int m = 0; m < num_agents(); ++m) {
        grl::PolicyNet net(no);
        Status s = grl::ApplyWeights(file_.agents(m), &net);
        if (!s.ok())
          Raise(Status::InvalidArgument(path_ + ": agent " + std::to_string(m) +
                                        ": " + s.message()));
        nets_.push_back(std::move(net));
      }
    }
    return nets_;
  }

  // The actions of `agents` at this turn of `env`, as Env.submit takes
  // them: each drawn as the trainer and the sims draw it (rl::ActInEnvs,
  // the turn's envs in the same groups), or the modes if deterministic.
  py::dict Act(Env& env, const py::object& agents, bool deterministic) {
    env.Turn(agents, "act");
    const genv::BatchEnv& b = env.batch();
    const std::vector<grl::PolicyNet>& nets = Nets(b.params());
    const int K = env.num_envs(), N = env.num_gus(), M = num_agents();
    ActionArrays out(K, N);
    auto pw = out.pairing.mutable_unchecked<2>();
    auto vw = out.velocity.mutable_unchecked<2>();
    auto ww = out.power.mutable_unchecked<1>();
    auto bw = out.bandwidth.mutable_unchecked<1>();
    std::vector<int> envs, group;
    grl::EnvActs acts;
    for (int a = 0; a < M; ++a) {
      envs.clear();
      for (int e = 0; e < K; ++e)
        if (env.agents_due()[e] == a) envs.push_back(e);
      if (envs.empty()) continue;
      const int G = grl::TurnGroupCount(static_cast<int>(envs.size()),
                                        grl::kDefaultTurnGroups,
                                        grl::kDefaultTurnGroupMin);
      for (int g = 0; g < G; ++g) {
        grl::TurnGroup(envs, g, G, &group);
        Raise(grl::ActInEnvs(nets[a], b, group, a, b.seed(), &acts,
                             deterministic));
        const grl::ActResult& r = acts.result;
        for (size_t i = 0; i < group.size(); ++i) {
          const int e = group[i];
          genv::AgentAction act;
          grl::EnvActionOf(nets[a], b, e, a, r, i, N, &act);
          for (int n = 0; n < N; ++n) pw(e, n) = r.pairing[i * N + n];
          for (int j = 0; j < 3; ++j) vw(e, j) = act.velocity[j];
          ww(e) = act.power_option;
          bw(e) = act.bandwidth_option;
        }
      }
    }
    return out.Dict();
  }

  // Mean episode reward per agent over `episodes` whole episodes (env ids
  // 0 .., one episode each) of `scenario` with `params`, every agent
  // playing its actor (sampled, or its modes): the rollout of
  // `gamatr-train --evaluate` (rl::NetRollout), so the same figures.
  std::vector<double> Evaluate(const std::string& scenario,
                               const py::dict& params, uint64_t seed,
                               int episodes, bool deterministic) {
    if (episodes < 1) throw py::value_error("episodes: must be >= 1");
    std::map<std::string, std::string> kv;
    for (const auto& item : params) {
      const std::string key = py::str(item.first).cast<std::string>();
      kv[key] = ParamText(key, item.second);
    }
    grl::NetRollout::Options o;
    Raise(genv::MakeParams(scenario, kv, &o.params));
    o.seed = seed;
    o.num_envs = episodes;
    o.deterministic = deterministic;
    const std::vector<grl::PolicyNet>& nets = Nets(o.params);
    std::unique_ptr<grl::NetRollout> rollout;
    Raise(grl::NetRollout::Create(o, &rollout));
    grl::RolloutBatch batch;
    {
      py::gil_scoped_release free_gil;
      Raise(rollout->Collect(0, file_.version(), nets, &batch));
    }
    return batch.MeanEpisodeReward();
  }

 private:
  std::string path_;
  gamatr::msg::PolicyFile file_;
  std::vector<grl::PolicyNet> nets_;  // built for the first env's layout
};

std::string EvalJson(const std::string& text) {
  std::string out;
  Raise(genv::EvalCase(text, &out));
  return out;
}

}  // namespace

PYBIND11_MODULE(_gamatr, m) {
  m.doc() = "gamatr's UAV-BS environment model (C++), batched";
  py::class_<Env>(m, "Env")
      .def(py::init<const std::string&, int, uint64_t, const py::dict&>(),
           py::arg("scenario"), py::arg("num_envs"), py::arg("seed"),
           py::arg("params"))
      .def_property_readonly("num_envs", &Env::num_envs)
      .def_property_readonly("num_agents", &Env::num_agents)
      .def_property_readonly("num_gus", &Env::num_gus)
      .def_property_readonly("obs_dim", &Env::obs_dim)
      .def_property_readonly("seed", &Env::seed)
      .def("describe", &Env::describe)
      .def("reset", &Env::Reset, py::arg("envs") = std::vector<int>{})
      .def("reseed", &Env::Reseed, py::arg("seed"))
      .def("order",
           [](py::object self) { return self.cast<Env&>().Order(self); })
      .def(
          "mask",
          [](py::object self, py::object agents) {
            return self.cast<Env&>().Mask(self, agents);
          },
          py::arg("agents"))
      .def(
          "observe",
          [](py::object self, py::object agents) {
            return self.cast<Env&>().Observe(self, agents);
          },
          py::arg("agents"))
      .def("submit", &Env::Submit, py::arg("agents"), py::arg("pairing"),
           py::arg("velocity"), py::arg("power_option"),
           py::arg("bandwidth_option"))
      .def("repair", &Env::Repair, py::arg("agents"), py::arg("pairing"))
      .def("observe_all", &Env::ObserveAll)
      .def("masks_at_start", &Env::MasksAtStart)
      .def("advance",
           [](py::object self) { return self.cast<Env&>().Advance(self); })
      .def("episodes", &Env::Episodes)
      .def("steps", &Env::Steps)
      .def("uav_positions", &Env::UavPositions)
      .def("gu_positions", &Env::GuPositions)
      .def("last_pairing", &Env::LastPairing)
      .def("last_rates", &Env::LastRates);
  py::class_<BuiltinPolicy>(m, "BuiltinPolicy")
      .def(py::init<const std::string&>(), py::arg("name"))
      .def_property_readonly("name", &BuiltinPolicy::name)
      .def("act", &BuiltinPolicy::Act, py::arg("env"), py::arg("agents"));
  py::class_<TrainedPolicy>(m, "TrainedPolicy")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("num_agents", &TrainedPolicy::num_agents)
      .def_property_readonly("algo", &TrainedPolicy::algo)
      .def_property_readonly("iteration", &TrainedPolicy::iteration)
      .def_property_readonly("version", &TrainedPolicy::version)
      .def("act", &TrainedPolicy::Act, py::arg("env"), py::arg("agents"),
           py::arg("deterministic") = false)
      .def("evaluate", &TrainedPolicy::Evaluate, py::arg("scenario"),
           py::arg("params"), py::arg("seed"), py::arg("episodes"),
           py::arg("deterministic") = false);
  m.def("eval_json", &EvalJson, py::arg("case_json"));
  m.def("preset_names", &genv::PresetNames);
  m.def("param_keys", &genv::ParamKeys);
}
