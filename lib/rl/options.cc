#include "rl/options.h"

#include <cmath>
#include <memory>
#include <sstream>

#include "common/fields.h"
#include "env/policies.h"
#include "gamatr.pb.h"

namespace gamatr::rl {

Status LookupAlgo(const std::string& name, AlgoSpec* out) {
  if (name == "ippo")
    *out = {UpdateKind::kPpo, CriticKind::kLocal};
  else if (name == "matr")
    *out = {UpdateKind::kSimultaneous, CriticKind::kMlp};
  else if (name == "hatrpo")
    *out = {UpdateKind::kSequential, CriticKind::kMlp};
  else if (name == "graph-matr")
    *out = {UpdateKind::kSequential, CriticKind::kGat};
  else if (name == "attention-matr")
    *out = {UpdateKind::kSequential, CriticKind::kAttention};
  else if (name == "ga-matr")
    *out = {UpdateKind::kSequential, CriticKind::kGa};
  else {
    std::string known;
    for (const auto& n : AlgoNames()) known += (known.empty() ? "" : ", ") + n;
    return Status::InvalidArgument("algo: unknown '" + name +
                                   "' (known: " + known + ")");
  }
  return Status::Ok();
}

std::vector<std::string> AlgoNames() {
  return {"ippo", "matr", "hatrpo", "graph-matr", "attention-matr", "ga-matr"};
}

namespace {

using Field = FieldRef<TrainOptions>;

const std::vector<Field>& Fields() {
#define I(n) Field::Int(#n, &TrainOptions::n)
#define D(n) Field::Double(#n, &TrainOptions::n)
#define B(n) Field::Bool(#n, &TrainOptions::n)
#define S(n) Field::String(#n, &TrainOptions::n)
  static const std::vector<Field> kFields = {
      S(algo),           I(envs),
      I(rollout_steps),  I(threads),
      I(actor_hidden),   I(critic_hidden),
      I(embed),          B(critic_gru),
      D(gamma),          D(gae_lambda),
      B(adv_norm),       B(value_norm),
      D(critic_lr),      I(critic_epochs),
      D(huber_delta),    D(value_clip),
      D(max_grad_norm),  S(trust_region),
      D(kl_threshold),   I(cg_iters),
      D(cg_damping),     D(ls_coef),
      I(ls_steps),       D(accept_ratio),
      I(fisher_every),   D(actor_lr),
      I(ppo_epochs),     D(ppo_clip),
      D(entropy_coef),   I(critic_chunk),
      I(actor_chunk),    B(pair_shared),
      B(vel_pool),       I(turn_groups),
      I(turn_group_min), D(ls_kl_rescale),
      B(step_curvature), I(critic_minibatches),
      S(imitate),        I(imitate_iterations),
      I(imitate_epochs), D(imitate_lr),
      I(gu_set),         D(init_vel_std),
      S(residual),       B(stagger),
  };
#undef I
#undef D
#undef B
#undef S
  return kFields;
}

Status Bad(const char* f, const std::string& why) {
  return Status::InvalidArgument(std::string(f) + ": " + why);
}

}  // namespace

Status TrainOptions::Validate() const {
  AlgoSpec spec;
  GAMATR_RETURN_IF_ERROR(LookupAlgo(algo, &spec));
  if (envs < 1 || envs > 65536) return Bad("envs", "must be in [1, 65536]");
  if (rollout_steps < 0) return Bad("rollout_steps", "must be >= 0 (0: T_max)");
  if (threads < 1) return Bad("threads", "must be >= 1");
  if (actor_hidden < 1) return Bad("actor_hidden", "must be >= 1");
  if (gu_set < 0 || gu_set > 65536)
    return Bad("gu_set", "must be in [0, 65536] (0: none)");
  if (turn_groups < 1 || turn_groups > 65536)
    return Bad("turn_groups", "must be in [1, 65536]");
  if (turn_group_min < 1 || turn_group_min > 65536)
    return Bad("turn_group_min", "must be in [1, 65536]");
  if (!(init_vel_std > 0 && init_vel_std <= 10))
    return Bad("init_vel_std", "must be in (0, 10]");
  if (critic_hidden < 1) return Bad("critic_hidden", "must be >= 1");
  if (embed < 1) return Bad("embed", "must be >= 1");
  if (!(gamma >= 0 && gamma < 1)) return Bad("gamma", "must be in [0, 1)");
  if (!(gae_lambda >= 0 && gae_lambda <= 1))
    return Bad("gae_lambda", "must be in [0, 1]");
  if (!(critic_lr > 0)) return Bad("critic_lr", "must be > 0");
  if (critic_epochs < 0) return Bad("critic_epochs", "must be >= 0");
  if (critic_minibatches < 1) return Bad("critic_minibatches", "must be >= 1");
  if (!(huber_delta > 0)) return Bad("huber_delta", "must be > 0");
  if (!(value_clip > 0)) return Bad("value_clip", "must be > 0");
  if (!(max_grad_norm > 0)) return Bad("max_grad_norm", "must be > 0");
  if (trust_region != "kl" && trust_region != "penalty") {
    return Bad("trust_region",
               "must be kl or penalty (got '" + trust_region + "')");
  }
  if (!(kl_threshold > 0)) return Bad("kl_threshold", "must be > 0");
  if (cg_iters < 1) return Bad("cg_iters", "must be >= 1");
  if (!(cg_damping >= 0)) return Bad("cg_damping", "must be >= 0");
  if (!(ls_coef > 0 && ls_coef < 1)) return Bad("ls_coef", "must be in (0, 1)");
  if (ls_steps < 1) return Bad("ls_steps", "must be >= 1");
  if (!(accept_ratio >= 0)) return Bad("accept_ratio", "must be >= 0");
  if (fisher_every < 1) return Bad("fisher_every", "must be >= 1");
  if (!(ls_kl_rescale >= 0 && ls_kl_rescale < 1))
    return Bad("ls_kl_rescale", "must be in [0, 1) (0: off)");
  if (critic_chunk < 0)
    return Bad("critic_chunk", "must be >= 0 (0: the whole batch)");
  if (actor_chunk < 0)
    return Bad("actor_chunk", "must be >= 0 (0: the whole batch)");
  if (!(actor_lr > 0)) return Bad("actor_lr", "must be > 0");
  if (ppo_epochs < 1) return Bad("ppo_epochs", "must be >= 1");
  if (!(ppo_clip > 0)) return Bad("ppo_clip", "must be > 0");
  if (!(entropy_coef >= 0)) return Bad("entropy_coef", "must be >= 0");
  if (!imitate.empty()) {
    std::unique_ptr<env::Policy> p;
    const Status s = env::MakeBuiltinPolicy(imitate, &p);
    if (!s.ok()) return Bad("imitate", s.message());
  }
  if (!residual.empty()) {
    std::unique_ptr<env::Policy> p;
    const Status s = env::MakeResidualBase(residual, &p);
    if (!s.ok()) return Bad("residual", s.message());
    if (!imitate.empty())
      return Bad("residual",
                 "not with imitate (the imitation fits the actor's own "
                 "action, not one added to a base)");
  }
  if (imitate_iterations < 1) return Bad("imitate_iterations", "must be >= 1");
  if (imitate_epochs < 1) return Bad("imitate_epochs", "must be >= 1");
  if (!(imitate_lr > 0)) return Bad("imitate_lr", "must be > 0");
  return Status::Ok();
}

Status ApplyTrainOverride(const std::string& key, const std::string& value,
                          TrainOptions* o) {
  return ApplyField(Fields(), "train.", key, value, o);
}

Status ApplyTrainOverrides(const std::map<std::string, std::string>& kv,
                           TrainOptions* o) {
  for (const auto& [k, v] : kv)
    GAMATR_RETURN_IF_ERROR(ApplyTrainOverride(k, v, o));
  return Status::Ok();
}

msg::ActorShape ActorShapeOf(const TrainOptions& o) {
  msg::ActorShape s;
  s.set_actor_hidden(static_cast<uint32_t>(o.actor_hidden));
  s.set_pair_shared(o.pair_shared);
  s.set_vel_pool(o.vel_pool);
  s.set_gu_set(static_cast<uint32_t>(o.gu_set));
  s.set_residual(o.residual);
  return s;
}

std::string DescribeTrainOptions(const TrainOptions& o) {
  return DescribeFields(Fields(), o);
}

}  // namespace gamatr::rl
