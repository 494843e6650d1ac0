#include "rl/learner.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <sstream>

#include "env/env.h"
#include "env/rng.h"
#include "gamatr.pb.h"
#include "rl/actor_jacobian.h"
#include "rl/actor_shape.h"
#include "rl/policy_weights.h"

namespace gamatr::rl {

namespace {

torch::Tensor Huber(const torch::Tensor& e, double delta) {
  torch::Tensor a = e.abs();
  return torch::where(a <= delta, 0.5 * e * e, delta * (a - 0.5 * delta));
}

// Per-agent tensors of a batch, rows = T * E.
struct AgentData {
  torch::Tensor obs;  // [B, D]
  ActionBatch act;
};

AgentData Slice(const RolloutBatch& b, const torch::Tensor& obs_all, int m) {
  const int64_t T = b.T, E = b.E, M = b.M, N = b.N;
  auto steps = [&](const auto* data, torch::ScalarType type, int64_t width) {
    torch::Tensor t =
        torch::from_blob(const_cast<void*>(static_cast<const void*>(data)),
                         {T, E, M, width}, type);
    return t.select(2, m).reshape({T * E, width}).clone();
  };
  AgentData d;
  d.obs = obs_all.narrow(0, 0, T).select(2, m).reshape({T * E, -1});
  d.act.vel = steps(b.vel.data(), torch::kFloat32, 3);
  d.act.pairing = steps(b.pairing.data(), torch::kUInt8, N).to(torch::kFloat32);
  d.act.allowed = steps(b.allowed.data(), torch::kUInt8, N).to(torch::kBool);
  d.act.count_lo =
      steps(b.count_lo.data(), torch::kInt16, 1).squeeze(1).to(torch::kLong);
  d.act.count_hi =
      steps(b.count_hi.data(), torch::kInt16, 1).squeeze(1).to(torch::kLong);
  d.act.power =
      steps(b.power.data(), torch::kInt8, 1).squeeze(1).to(torch::kLong);
  d.act.bandwidth =
      steps(b.bandwidth.data(), torch::kInt8, 1).squeeze(1).to(torch::kLong);
  return d;
}

// Row ranges [start, start + n) covering `rows` rows, `chunk` at a time
// (0: all at once).
std::vector<std::pair<int64_t, int64_t>> RowChunks(int64_t rows,
                                                   int64_t chunk) {
  if (chunk <= 0 || chunk > rows) chunk = rows;
  std::vector<std::pair<int64_t, int64_t>> out;
  for (int64_t r = 0; r < rows; r += chunk)
    out.emplace_back(r, std::min(chunk, rows - r));
  return out;
}

// How the critic's passes split tensors of a [T, E, ...] batch. Without a
// GRU the time axis is a batch axis: a chunk is a range of the T * E flat
// rows, shaped [n, 1, ...]. With it a chunk is a range of envs over the
// whole time axis, [T, n, ...].
class CriticChunks {
 public:
  CriticChunks(int64_t T, int64_t E, bool recurrent, int64_t chunk)
      : T_(T), E_(E), recurrent_(recurrent) {
    ranges_ =
        recurrent
            ? RowChunks(E, chunk > 0 ? std::max<int64_t>(1, chunk / T) : 0)
            : RowChunks(T * E, chunk);
  }
  size_t size() const { return ranges_.size(); }
  torch::Tensor Take(const torch::Tensor& x, size_t i) const {
    const auto [start, n] = ranges_[i];
    if (recurrent_) return x.narrow(1, start, n);
    return x.flatten(0, 1).unsqueeze(1).narrow(0, start, n);
  }
  // The chunks' results back as [T, E, ...].
  torch::Tensor Join(const std::vector<torch::Tensor>& parts) const {
    if (recurrent_) return torch::cat(parts, 1);
    torch::Tensor flat = torch::cat(parts, 0).squeeze(1);
    std::vector<int64_t> shape = {T_, E_};
    for (int64_t d = 1; d < flat.dim(); ++d) shape.push_back(flat.size(d));
    return flat.reshape(shape);
  }

 private:
  int64_t T_, E_;
  bool recurrent_;
  std::vector<std::pair<int64_t, int64_t>> ranges_;
};

using Chunks = std::vector<std::pair<int64_t, int64_t>>;

// The old policy on one agent's batch: its outputs and log-probabilities,
// and for a trust-region step the surrogate's value and gradient at the
// old parameters (the ratio is exp(0) = 1 there): one forward of the batch
// serves both.
struct OldPolicy {
  HeadOutputs h;
  torch::Tensor total, pair;
  SurrogateGradient first;
};

// `w`: the surrogate's weights; R: the batch's rows.
OldPolicy EvaluateOldPolicy(Actor& actor, const AgentData& d,
                            const torch::Tensor& w, const Chunks& chunks,
                            int64_t R, bool trust_region) {
  OldPolicy old;
  std::optional<torch::NoGradGuard> no_grad;
  if (!trust_region) no_grad.emplace();
  const std::vector<torch::Tensor> params = actor->parameters();
  std::vector<HeadOutputs> heads;
  std::vector<torch::Tensor> totals, pairs;
  for (const auto& [r0, n] : chunks) {
    HeadOutputs h = actor->forward(d.obs.narrow(0, r0, n));
    LogProbs lp = ComputeLogProbs(h, d.act.Narrow(r0, n));
    const torch::Tensor total = lp.total.detach();
    if (trust_region) {
      torch::Tensor l =
          (torch::exp(lp.total - total) * w.narrow(0, r0, n)).sum() /
          static_cast<double>(R);
      old.first.value += l.item<double>();
      torch::Tensor g = FlatGrad(l, params);
      old.first.grad = old.first.grad.defined() ? old.first.grad + g : g;
    }
    heads.push_back(h.Detached());
    totals.push_back(total);
    pairs.push_back(lp.pairing.detach());
  }
  old.h = HeadOutputs::Cat(heads);
  old.total = torch::cat(totals, 0);
  old.pair = torch::cat(pairs, 0);
  return old;
}

// The current actor's log-probabilities and KL(old || current) on the
// whole batch, chunk by chunk, without a graph.
void EvaluateRows(Actor& actor, const AgentData& d, const OldPolicy& old,
                  const Chunks& chunks, torch::Tensor* total,
                  torch::Tensor* kl) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> totals, kls;
  for (const auto& [r0, n] : chunks) {
    HeadOutputs h = actor->forward(d.obs.narrow(0, r0, n));
    const ActionBatch a = d.act.Narrow(r0, n);
    totals.push_back(ComputeLogProbs(h, a).total);
    kls.push_back(
        JointKl(old.h.Narrow(r0, n), h, a, old.pair.narrow(0, r0, n)));
  }
  *total = torch::cat(totals, 0);
  *kl = torch::cat(kls, 0);
}

// ippo: PPO-clip epochs with an entropy bonus on advantages `a_m`.
void PpoEpochs(Actor& actor, torch::optim::Adam& opt, const AgentData& d,
               const torch::Tensor& a_m, const OldPolicy& old,
               const Chunks& chunks, int64_t R, const TrainOptions& o) {
  for (int ep = 0; ep < o.ppo_epochs; ++ep) {
    // The loss is a mean over the batch: each chunk adds its sum / R to
    // the gradient.
    opt.zero_grad();
    for (const auto& [r0, n] : chunks) {
      HeadOutputs h = actor->forward(d.obs.narrow(0, r0, n));
      LogProbs lp = ComputeLogProbs(h, d.act.Narrow(r0, n));
      torch::Tensor ratio = torch::exp(lp.total - old.total.narrow(0, r0, n));
      torch::Tensor a_c = a_m.narrow(0, r0, n);
      torch::Tensor surr =
          torch::min(ratio * a_c,
                     torch::clamp(ratio, 1 - o.ppo_clip, 1 + o.ppo_clip) * a_c);
      torch::Tensor ent = JointEntropy(h, lp.pairing);
      torch::Tensor loss =
          (-surr.sum() - o.entropy_coef * ent.sum()) / static_cast<double>(R);
      loss.backward();
    }
    torch::nn::utils::clip_grad_norm_(actor->parameters(), o.max_grad_norm);
    opt.step();
  }
}

// The trust region of the train options; the penalty form's C from the
// surrogate's weights `w`.
TrustRegionOptions TrustRegionOf(const TrainOptions& o,
                                 const torch::Tensor& w) {
  TrustRegionOptions tr;  // every field from the train options
  tr.kl_threshold = o.kl_threshold;
  tr.cg_iters = o.cg_iters;
  tr.cg_damping = o.cg_damping;
  tr.ls_coef = o.ls_coef;
  tr.ls_steps = o.ls_steps;
  tr.accept_ratio = o.accept_ratio;
  tr.ls_kl_rescale = o.ls_kl_rescale;
  tr.penalty = o.trust_region == "penalty";
  if (tr.penalty) {
    double eps = w.abs().max().item<double>();
    tr.penalty_c = 4 * o.gamma * eps / ((1 - o.gamma) * (1 - o.gamma));
  }
  return tr;
}

// One trust-region step of `actor` on surrogate weights `w`. One chunked
// forward pass per line-search trial; if the step is accepted, *total and
// *kl are its log-probabilities and KL on the batch.
TrustRegionResult TrustRegionUpdate(Actor& actor, const AgentData& d,
                                    const torch::Tensor& w,
                                    const OldPolicy& old, const Chunks& chunks,
                                    const TrainOptions& o, torch::Tensor* total,
                                    torch::Tensor* kl) {
  torch::Tensor trial_total, trial_kl;
  TrustRegionProblem pb;
  pb.params = actor->parameters();
  pb.gradient = [&] { return old.first; };
  pb.evaluate = [&] {
    EvaluateRows(actor, d, old, chunks, &trial_total, &trial_kl);
    LineSearchPoint pt;
    pt.surrogate =
        (torch::exp(trial_total - old.total) * w).mean().item<double>();
    pt.kl = trial_kl.mean().item<double>();
    pt.kl_max = trial_kl.max().item<double>();
    return pt;
  };
  const TrustRegionOptions tr = TrustRegionOf(o, w);
  // F v as J^T H J v with the heads' output-space Fisher at the old policy
  // (the Hessian of the mean KL, without differentiating the pairing head's
  // count DP twice), on every fisher_every-th sample.
  const int64_t every = o.fisher_every;
  const torch::Tensor fisher_obs =
      every == 1 ? d.obs : d.obs.slice(0, 0, d.obs.size(0), every);
  const OutputFisher fisher(old.h.EveryRow(every), d.act.EveryRow(every));
  const ActorJacobian jacobian(actor, fisher_obs);
  pb.fisher = [&](const torch::Tensor& v) {
    return jacobian.Transpose(fisher.Apply(jacobian.Apply(v)));
  };
  // The step size from the whole batch's curvature along the direction
  // (J v chunk by chunk, no backward pass): the KL the line search checks
  // is the whole batch's.
  std::optional<OutputFisher> fisher_all;
  if (every > 1 && o.step_curvature) {
    fisher_all.emplace(old.h, d.act);
    pb.curvature = [&](const torch::Tensor& v) {
      std::vector<HeadOutputs> jv;
      for (const auto& [r0, n] : chunks)
        jv.push_back(ActorJacobian(actor, d.obs.narrow(0, r0, n)).Apply(v));
      return fisher_all->Quadratic(HeadOutputs::Cat(jv));
    };
  }
  TrustRegionResult r = TrustRegionStep(pb, tr);
  if (r.accepted) {
    *total = trial_total;
    *kl = trial_kl;
  }
  return r;
}

}  // namespace

// What the actors' and the critic's phases of an update share: the batch's
// observations, the critic's old outputs, its targets and the advantages.
struct Learner::Targets {
  torch::Tensor obs;     // [T + 1, E, M, D]
  torch::Tensor starts;  // [T + 1, E]: no episode starts inside a batch
  torch::Tensor v_old;   // critic outputs (normalised space if value_norm)
  torch::Tensor targets;
  torch::Tensor adv;  // [T * E, M]
  double value_mean = 0;
};

Status Learner::Create(const TrainOptions& o, const env::EnvParams& p,
                       uint64_t seed, std::unique_ptr<Learner>* out) {
  GAMATR_RETURN_IF_ERROR(o.Validate());
  GAMATR_RETURN_IF_ERROR(p.Validate());
  GAMATR_RETURN_IF_ERROR(CheckRolloutSteps(o, p.T_max));
  AlgoSpec spec;
  GAMATR_RETURN_IF_ERROR(LookupAlgo(o.algo, &spec));
  ActorOptions actor;
  actor.init_log_std = std::log(o.init_vel_std);
  GAMATR_RETURN_IF_ERROR(
      ActorNetOptions(ActorShapeOf(o), env::MakeObsLayout(p), &actor.net));
  out->reset(new Learner(o, spec, p, seed, actor));
  return Status::Ok();
}

Learner::Learner(const TrainOptions& o, const AlgoSpec& spec,
                 const env::EnvParams& p, uint64_t seed, const ActorOptions& ao)
    : options_(o),
      spec_(spec),
      seed_(seed),
      M_(p.M),
      N_(p.N),
      D_(env::ObservationDim(p)) {
  torch::manual_seed(seed);
  for (int m = 0; m < M_; ++m) actors_.emplace_back(ao);
  CriticOptions co;
  co.kind = spec.critic;
  co.num_agents = M_;
  co.num_gus = N_;
  co.obs_dim = D_;
  co.obs_margin = p.obs_margin;
  co.obs_log_distance = p.obs_log_distance;
  co.hidden = o.critic_hidden;
  co.embed = o.embed;
  co.gru = o.critic_gru;
  critic_ = Critic(co);
  value_norm_ = ValueNorm(M_);
  critic_opt_ = std::make_unique<torch::optim::Adam>(
      critic_->parameters(), torch::optim::AdamOptions(o.critic_lr).eps(1e-5));
  if (spec.update == UpdateKind::kPpo) {
    for (int m = 0; m < M_; ++m) {
      actor_opts_.push_back(std::make_unique<torch::optim::Adam>(
          actors_[m]->parameters(),
          torch::optim::AdamOptions(o.actor_lr).eps(1e-5)));
    }
  }
}

std::vector<int> Learner::UpdateOrder() const {
  std::vector<int> order(M_);
  for (int m = 0; m < M_; ++m) order[m] = m;
  if (spec_.update != UpdateKind::kSequential) return order;
  env::Counter c;
  c.env = 0xFFFFFFFFu;  // reserved: not an env id
  c.episode = static_cast<uint32_t>(iteration_);
  c.step = static_cast<uint32_t>(iteration_ >> 32);
  c.purpose = env::Purpose::kOrder;
  env::CounterStream rs(seed_, c);
  for (int k = M_ - 1; k > 0; --k) {
    int j = std::min(k, static_cast<int>(rs.Next() * (k + 1)));
    std::swap(order[k], order[j]);
  }
  return order;
}

Learner::Targets Learner::ComputeTargets(const RolloutBatch& b) {
  const int64_t T = b.T, E = b.E, M = M_;
  const TrainOptions& o = options_;
  Targets t;
  t.obs = torch::from_blob(const_cast<float*>(b.obs.data()), {T + 1, E, M, D_},
                           torch::kFloat32)
              .clone();
  t.starts = torch::zeros({T + 1, E}, torch::kBool);
  torch::Tensor rewards = torch::from_blob(const_cast<float*>(b.reward.data()),
                                           {T, E, M}, torch::kFloat32)
                              .clone();
  torch::Tensor values;
  {
    torch::NoGradGuard no_grad;
    const CriticChunks cc(T + 1, E, o.critic_gru, o.critic_chunk);
    std::vector<torch::Tensor> parts;
    for (size_t i = 0; i < cc.size(); ++i)
      parts.push_back(
          critic_->forward(cc.Take(t.obs, i), cc.Take(t.starts, i)));
    t.v_old = cc.Join(parts);  // [T+1, E, M]
    values = o.value_norm ? value_norm_->Denormalize(t.v_old) : t.v_old;
  }
  // The batch ends at the time limit or at a rollout cut; the value is
  // bootstrapped at either. Episodes never end inside a batch (the window
  // divides T_max).
  torch::Tensor episode_end = torch::zeros({T, E, M});
  episode_end[T - 1].fill_(1.0);
  torch::Tensor terminal = torch::zeros({T, E, M});
  GaeResult g = Gae(rewards, values.narrow(0, 0, T), values.narrow(0, 1, T),
                    terminal, episode_end, o.gamma, o.gae_lambda);
  t.targets = g.returns;
  if (o.value_norm) {
    value_norm_->Update(g.returns.reshape({-1, M}));
    t.targets = value_norm_->Normalize(g.returns);
  }
  t.adv = g.advantages.reshape({T * E, M});
  if (o.adv_norm) {
    t.adv = (t.adv - t.adv.mean(0, true)) / (t.adv.std(0, true, true) + 1e-5);
  }
  t.value_mean = values.mean().item<double>();
  return t;
}

void Learner::UpdateActors(const RolloutBatch& b, const Targets& t,
                           UpdateStats* st) {
  const TrainOptions& o = options_;
  st->order = UpdateOrder();
  st->agents.clear();
  const int64_t R = static_cast<int64_t>(b.T) * b.E;
  const Chunks chunks = RowChunks(R, o.actor_chunk);
  torch::Tensor factor = torch::ones({R});
  const bool trust_region = spec_.update != UpdateKind::kPpo;
  const bool sequential = spec_.update == UpdateKind::kSequential;
  for (int m : st->order) {
    if (!frozen_.empty() && frozen_[m]) continue;
    const AgentData d = Slice(b, t.obs, m);
    Actor& actor = actors_[m];
    torch::Tensor a_m = t.adv.select(1, m).contiguous();
    // The surrogate's weights: the advantage, times the compounding factor
    // of the agents updated before this one in a sequential update.
    const torch::Tensor w = sequential ? a_m * factor : a_m;
    const OldPolicy old =
        EvaluateOldPolicy(actor, d, w, chunks, R, trust_region);
    // Log-probabilities and KL of the updated actor on the batch.
    torch::Tensor accepted_total, accepted_kl;
    AgentUpdateStats as;
    as.agent = m;
    as.factor = sequential ? factor.clone() : torch::ones_like(factor);
    if (!trust_region) {
      PpoEpochs(actor, *actor_opts_[m], d, a_m, old, chunks, R, o);
    } else {
      const TrustRegionResult r = TrustRegionUpdate(
          actor, d, w, old, chunks, o, &accepted_total, &accepted_kl);
      as.accepted = r.accepted;
      as.backtracks = r.backtracks;
      as.improvement = r.accepted ? r.improvement : 0.0;
    }
    if (!accepted_total.defined())
      EvaluateRows(actor, d, old, chunks, &accepted_total, &accepted_kl);
    as.kl = accepted_kl.mean().item<double>();
    factor = factor * torch::exp(accepted_total - old.total);
    st->agents.push_back(as);
  }
}

double Learner::UpdateCritic(const Targets& t) {
  // Per epoch, one clipped step per minibatch (the whole batch unless
  // critic_minibatches > 1). A minibatch's loss is a mean over its values;
  // each chunk adds its sum / count to the gradient.
  const TrainOptions& o = options_;
  const int64_t T = t.obs.size(0) - 1, E = t.obs.size(1), M = M_;
  const torch::Tensor obs_t = t.obs.narrow(0, 0, T);
  const torch::Tensor starts_t = t.starts.narrow(0, 0, T);
  const torch::Tensor v_prev = t.v_old.narrow(0, 0, T);
  // The units a minibatch is drawn from: the T * E rows, or with a GRU the
  // E env columns (a recurrent pass needs whole columns).
  const int64_t units = o.critic_gru ? E : T * E;
  const int64_t k = std::min<int64_t>(o.critic_minibatches, units);
  // A minibatch's tensors as [T', E', ...]: the units it holds, in the
  // shuffled order.
  auto gather = [&](const torch::Tensor& x, const torch::Tensor& idx) {
    if (o.critic_gru) return x.index_select(1, idx);
    return x.flatten(0, 1).index_select(0, idx).unsqueeze(0);
  };
  double loss_sum = 0;
  for (int ep = 0; ep < o.critic_epochs; ++ep) {
    const std::vector<int64_t> perm =
        k > 1 ? MinibatchOrder(seed_, iteration_, ep, units)
              : std::vector<int64_t>();
    double epoch_loss = 0;
    for (int64_t mb = 0; mb < k; ++mb) {
      const int64_t lo = units * mb / k, hi = units * (mb + 1) / k;
      torch::Tensor ob = obs_t, stb = starts_t, vpb = v_prev, tgb = t.targets;
      int64_t Tb = T, Eb = E;
      if (k > 1) {
        const torch::Tensor idx = torch::from_blob(
            const_cast<int64_t*>(perm.data()) + lo, {hi - lo}, torch::kLong);
        ob = gather(obs_t, idx);
        stb = gather(starts_t, idx);
        vpb = gather(v_prev, idx);
        tgb = gather(t.targets, idx);
        Tb = ob.size(0);
        Eb = ob.size(1);
      }
      const CriticChunks cc(Tb, Eb, o.critic_gru, o.critic_chunk);
      const double count = static_cast<double>(Tb * Eb * M);
      critic_opt_->zero_grad();
      for (size_t i = 0; i < cc.size(); ++i) {
        torch::Tensor v = critic_->forward(cc.Take(ob, i), cc.Take(stb, i));
        torch::Tensor vp = cc.Take(vpb, i), tg = cc.Take(tgb, i);
        torch::Tensor clipped =
            vp + (v - vp).clamp(-o.value_clip, o.value_clip);
        torch::Tensor loss = torch::max(Huber(v - tg, o.huber_delta),
                                        Huber(clipped - tg, o.huber_delta))
                                 .sum() /
                             count;
        loss.backward();
        epoch_loss += loss.item<double>() / static_cast<double>(k);
      }
      torch::nn::utils::clip_grad_norm_(critic_->parameters(), o.max_grad_norm);
      critic_opt_->step();
    }
    loss_sum += epoch_loss;
  }
  return o.critic_epochs > 0 ? loss_sum / o.critic_epochs : 0.0;
}

Status Learner::Update(const RolloutBatch& b, UpdateStats* st) {
  if (b.M != M_ || b.N != N_ || b.D != D_) {
    return Status::InvalidArgument(
        "batch: shape does not match the learner (M, N, D)");
  }
  GAMATR_RETURN_IF_ERROR(b.Validate());
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  // 1. Values and GAE targets; 2. the actors; 3. the critic.
  Clock::time_point phase = Clock::now();
  const Targets t = ComputeTargets(b);
  st->value_mean = t.value_mean;
  st->values_s = seconds_since(phase);
  phase = Clock::now();
  UpdateActors(b, t, st);
  st->actors_s = seconds_since(phase);
  phase = Clock::now();
  st->critic_loss = UpdateCritic(t);
  st->critic_s = seconds_since(phase);
  ++iteration_;
  ++version_;
  return Status::Ok();
}

Status Learner::Imitate(const RolloutBatch& b, int epochs, double lr,
                        ImitationStats* st) {
  if (b.M != M_ || b.N != N_ || b.D != D_) {
    return Status::InvalidArgument(
        "batch: shape does not match the learner (M, N, D)");
  }
  if (epochs < 1) return Status::InvalidArgument("epochs: must be >= 1");
  GAMATR_RETURN_IF_ERROR(b.Validate());
  const Targets t = ComputeTargets(b);
  const int64_t R = static_cast<int64_t>(b.T) * b.E;
  const Chunks chunks = RowChunks(R, options_.actor_chunk);
  if (imitation_opts_.empty()) {
    for (int m = 0; m < M_; ++m) {
      imitation_opts_.push_back(std::make_unique<torch::optim::Adam>(
          actors_[m]->parameters(), torch::optim::AdamOptions(lr).eps(1e-5)));
    }
  }
  st->agents.clear();
  for (int m = 0; m < M_; ++m) {
    if (!frozen_.empty() && frozen_[m]) continue;
    const AgentData d = Slice(b, t.obs, m);
    Actor& actor = actors_[m];
    torch::optim::Adam& opt = *imitation_opts_[m];
    for (auto& g : opt.param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    ImitationStats::Agent as;
    as.agent = m;
    for (int ep = 0; ep < epochs; ++ep) {
      opt.zero_grad();
      double vel = 0, pair = 0, power = 0, bw = 0;
      for (const auto& [r0, n] : chunks) {
        const HeadOutputs h = actor->forward(d.obs.narrow(0, r0, n));
        const ActionBatch a = d.act.Narrow(r0, n);
        const torch::Tensor vel_err =
            (h.vel_mean - a.vel.clamp(-1.0, 1.0)).pow(2).sum(1);
        const torch::Tensor pair_nll = -PairingLogProb(
            h.pair_logits, a.allowed, a.pairing, a.count_lo, a.count_hi);
        const torch::Tensor power_nll = torch::nn::functional::cross_entropy(
            h.power_logits, a.power,
            torch::nn::functional::CrossEntropyFuncOptions().reduction(
                torch::kNone));
        const torch::Tensor bw_nll = torch::nn::functional::cross_entropy(
            h.bw_logits, a.bandwidth,
            torch::nn::functional::CrossEntropyFuncOptions().reduction(
                torch::kNone));
        const torch::Tensor loss =
            (vel_err + pair_nll + power_nll + bw_nll).sum() /
            static_cast<double>(R);
        loss.backward();
        vel += vel_err.sum().item<double>();
        pair += pair_nll.sum().item<double>();
        power += (h.power_logits.argmax(1) == a.power).sum().item<double>();
        bw += (h.bw_logits.argmax(1) == a.bandwidth).sum().item<double>();
      }
      torch::nn::utils::clip_grad_norm_(actor->parameters(),
                                        options_.max_grad_norm);
      opt.step();
      as.vel_mse = vel / R;
      as.pairing_nll = pair / R;
      as.power_match = power / R;
      as.bandwidth_match = bw / R;
    }
    st->agents.push_back(as);
  }
  st->critic_loss = UpdateCritic(t);
  ++version_;
  return Status::Ok();
}

Status Learner::SetFrozen(const std::vector<bool>& frozen) {
  if (!frozen.empty() && static_cast<int>(frozen.size()) != M_) {
    return Status::InvalidArgument("frozen: need one flag per agent (" +
                                   std::to_string(M_) + ")");
  }
  frozen_ = frozen;
  return Status::Ok();
}

std::vector<std::pair<std::string, torch::Tensor>> Learner::ActorParameters(
    int m) const {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& kv : actors_[m]->named_parameters()) {
    out.emplace_back(kv.key(), kv.value().detach().clone());
  }
  return out;
}

Status Learner::SetActorParameters(
    int m, const std::vector<std::pair<std::string, torch::Tensor>>& p) {
  if (m < 0 || m >= M_) return Status::InvalidArgument("agent: out of range");
  auto named = actors_[m]->named_parameters();
  if (p.size() != named.size()) {
    return Status::InvalidArgument("weights: " + std::to_string(p.size()) +
                                   " tensors, expected " +
                                   std::to_string(named.size()));
  }
  for (const auto& [name, t] : p) {
    torch::Tensor* dst = named.find(name);
    if (!dst)
      return Status::InvalidArgument("weights: unknown tensor '" + name + "'");
    if (dst->sizes() != t.sizes()) {
      return Status::InvalidArgument("weights: tensor '" + name +
                                     "' has the wrong shape");
    }
  }
  torch::NoGradGuard no_grad;
  for (const auto& [name, t] : p) named.find(name)->copy_(t);
  return Status::Ok();
}

namespace {

// `data` as the file `path`, flushed to disk; on failure the file is
// removed and the error names it with errno's text.
Status WriteFileSynced(const std::string& path, const std::string& data) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0)
    return Status::IoError(path + ": cannot create: " + std::strerror(errno));
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "no progress";
      ::close(fd);
      std::remove(path.c_str());
      return Status::IoError(path + ": write failed after " +
                             std::to_string(done) + " of " +
                             std::to_string(data.size()) + " bytes: " + why);
    }
    done += static_cast<size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_errno = errno;
  if (::close(fd) != 0 || !synced) {
    const int e = synced ? errno : sync_errno;
    std::remove(path.c_str());
    return Status::IoError(path + ": fsync failed: " + std::strerror(e));
  }
  return Status::Ok();
}

}  // namespace

Status Learner::Save(const std::string& path) const {
  try {
    torch::serialize::OutputArchive ar;
    for (int m = 0; m < M_; ++m) {
      torch::serialize::OutputArchive a;
      actors_[m]->save(a);
      ar.write("actor" + std::to_string(m), a);
      if (!actor_opts_.empty()) {
        torch::serialize::OutputArchive oa;
        actor_opts_[m]->save(oa);
        ar.write("actor_opt" + std::to_string(m), oa);
      }
    }
    torch::serialize::OutputArchive c, v, co;
    critic_->save(c);
    value_norm_->save(v);
    critic_opt_->save(co);
    ar.write("critic", c);
    ar.write("value_norm", v);
    ar.write("critic_opt", co);
    ar.write("meta",
             torch::tensor({iteration_, version_, static_cast<int64_t>(seed_),
                            static_cast<int64_t>(M_), static_cast<int64_t>(N_),
                            static_cast<int64_t>(D_)}));
    std::vector<int64_t> algo(options_.algo.begin(), options_.algo.end());
    ar.write("algo", torch::tensor(algo));
    ar.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
    // Serialised in memory first: LibTorch's file writer aborts the
    // process when a write fails (a full disk), from its destructor.
    std::ostringstream bytes;
    ar.save_to(bytes);
    const std::string tmp = path + ".tmp";
    GAMATR_RETURN_IF_ERROR(WriteFileSynced(tmp, bytes.str()));
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::remove(tmp.c_str());
      return Status::IoError(path + ": rename of the checkpoint failed");
    }
    // The rename is durable once the directory entry is on disk.
    const auto slash = path.find_last_of('/');
    const std::string dir =
        slash == std::string::npos ? "." : path.substr(0, slash + 1);
    int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (dfd < 0 || ::fsync(dfd) != 0) {
      if (dfd >= 0) ::close(dfd);
      return Status::IoError(path +
                             ": fsync of the checkpoint's directory failed");
    }
    ::close(dfd);
  } catch (const c10::Error& e) {
    return Status::IoError(path + ": " + e.what_without_backtrace());
  }
  return SavePolicyFile(PolicyFilePath(path));
}

Status Learner::SavePolicyFile(const std::string& path) const {
  msg::PolicyFile f;
  f.set_format(kPolicyFileFormat);
  f.set_algo(options_.algo);
  f.set_iteration(iteration_);
  f.set_version(version_);
  f.set_seed(seed_);
  f.set_num_agents(static_cast<uint32_t>(M_));
  f.set_num_gus(static_cast<uint32_t>(N_));
  f.set_obs_dim(static_cast<uint32_t>(D_));
  *f.mutable_actor() = ActorShapeOf(options_);
  PolicyNet net;
  for (int m = 0; m < M_; ++m) {
    GAMATR_RETURN_IF_ERROR(CopyToPolicyNet(actors_[m], &net));
    msg::PolicyWeights* w = f.add_agents();
    w->set_agent(static_cast<uint32_t>(m));
    w->set_version(version_);
    TensorsToMessage(net, w);
  }
  const std::string tmp = path + ".tmp";
  GAMATR_RETURN_IF_ERROR(WriteFileSynced(tmp, f.SerializeAsString()));
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status::IoError(path + ": rename of the policy file failed");
  }
  return Status::Ok();
}

Status Learner::CheckpointAlgo(const std::string& path, std::string* out) {
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor algo;
    ar.read("algo", algo);
    out->clear();
    for (int64_t i = 0; i < algo.numel(); ++i)
      out->push_back(static_cast<char>(algo[i].item<int64_t>()));
  } catch (const c10::Error& e) {
    return Status::InvalidArgument(
        path + ": not a readable checkpoint: " + e.what_without_backtrace());
  }
  return Status::Ok();
}

Status Learner::Load(const std::string& path) {
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    torch::Tensor meta, algo, rng;
    ar.read("meta", meta);
    ar.read("algo", algo);
    std::string name;
    for (int64_t i = 0; i < algo.numel(); ++i)
      name.push_back(static_cast<char>(algo[i].item<int64_t>()));
    if (name != options_.algo) {
      return Status::InvalidArgument(path + ": checkpoint is for algo '" +
                                     name + "', not '" + options_.algo + "'");
    }
    if (meta[3].item<int64_t>() != M_ || meta[4].item<int64_t>() != N_ ||
        meta[5].item<int64_t>() != D_) {
      return Status::InvalidArgument(
          path + ": checkpoint is for another scenario (M, N)");
    }
    for (int m = 0; m < M_; ++m) {
      torch::serialize::InputArchive a;
      ar.read("actor" + std::to_string(m), a);
      actors_[m]->load(a);
      if (!actor_opts_.empty()) {
        torch::serialize::InputArchive oa;
        ar.read("actor_opt" + std::to_string(m), oa);
        actor_opts_[m]->load(oa);
      }
    }
    torch::serialize::InputArchive c, v, co;
    ar.read("critic", c);
    ar.read("value_norm", v);
    ar.read("critic_opt", co);
    critic_->load(c);
    value_norm_->load(v);
    critic_opt_->load(co);
    ar.read("torch_rng", rng);
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    gen.set_state(rng);
    iteration_ = meta[0].item<int64_t>();
    version_ = meta[1].item<int64_t>();
    seed_ = static_cast<uint64_t>(meta[2].item<int64_t>());
  } catch (const c10::Error& e) {
    return Status::InvalidArgument(
        path + ": not a readable checkpoint: " + e.what_without_backtrace());
  }
  return Status::Ok();
}

}  // namespace gamatr::rl
