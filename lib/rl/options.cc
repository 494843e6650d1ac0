#include "rl/options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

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

enum class Kind { kInt, kDouble, kBool, kString };
struct Field {
  const char* key;
  Kind kind;
  int TrainOptions::*i;
  double TrainOptions::*d;
  bool TrainOptions::*b;
  std::string TrainOptions::*s;
};
#define I(n) \
  Field { #n, Kind::kInt, &TrainOptions::n, nullptr, nullptr, nullptr }
#define D(n) \
  Field { #n, Kind::kDouble, nullptr, &TrainOptions::n, nullptr, nullptr }
#define B(n) \
  Field { #n, Kind::kBool, nullptr, nullptr, &TrainOptions::n, nullptr }
#define S(n) \
  Field { #n, Kind::kString, nullptr, nullptr, nullptr, &TrainOptions::n }
const Field kFields[] = {
    S(algo),          I(envs),         I(threads),      I(actor_hidden),
    I(critic_hidden), I(embed),        B(critic_gru),   D(gamma),
    D(gae_lambda),    B(adv_norm),     B(value_norm),   D(critic_lr),
    I(critic_epochs), D(huber_delta),  D(value_clip),   D(max_grad_norm),
    S(trust_region),  D(kl_threshold), I(cg_iters),     D(cg_damping),
    D(ls_coef),       I(ls_steps),     D(accept_ratio), D(actor_lr),
    I(ppo_epochs),    D(ppo_clip),     D(entropy_coef),
};
#undef I
#undef D
#undef B
#undef S

Status Bad(const char* f, const std::string& why) {
  return Status::InvalidArgument(std::string(f) + ": " + why);
}

}  // namespace

Status TrainOptions::Validate() const {
  AlgoSpec spec;
  GAMATR_RETURN_IF_ERROR(LookupAlgo(algo, &spec));
  if (envs < 1) return Bad("envs", "must be >= 1");
  if (threads < 1) return Bad("threads", "must be >= 1");
  if (actor_hidden < 1) return Bad("actor_hidden", "must be >= 1");
  if (critic_hidden < 1) return Bad("critic_hidden", "must be >= 1");
  if (embed < 1) return Bad("embed", "must be >= 1");
  if (!(gamma >= 0 && gamma < 1)) return Bad("gamma", "must be in [0, 1)");
  if (!(gae_lambda >= 0 && gae_lambda <= 1))
    return Bad("gae_lambda", "must be in [0, 1]");
  if (!(critic_lr > 0)) return Bad("critic_lr", "must be > 0");
  if (critic_epochs < 0) return Bad("critic_epochs", "must be >= 0");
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
  if (!(actor_lr > 0)) return Bad("actor_lr", "must be > 0");
  if (ppo_epochs < 1) return Bad("ppo_epochs", "must be >= 1");
  if (!(ppo_clip > 0)) return Bad("ppo_clip", "must be > 0");
  if (!(entropy_coef >= 0)) return Bad("entropy_coef", "must be >= 0");
  return Status::Ok();
}

Status ApplyTrainOverride(const std::string& key, const std::string& value,
                          TrainOptions* o) {
  for (const Field& f : kFields) {
    if (key != f.key) continue;
    char* end = nullptr;
    errno = 0;
    switch (f.kind) {
      case Kind::kInt: {
        long v = std::strtol(value.c_str(), &end, 10);
        if (value.empty() || *end || errno || v < -1000000000 ||
            v > 1000000000) {
          return Bad(f.key, "expected an integer, got '" + value + "'");
        }
        o->*(f.i) = static_cast<int>(v);
        return Status::Ok();
      }
      case Kind::kDouble: {
        double v = std::strtod(value.c_str(), &end);
        if (value.empty() || *end || errno == ERANGE || !std::isfinite(v)) {
          return Bad(f.key, "expected a number, got '" + value + "'");
        }
        o->*(f.d) = v;
        return Status::Ok();
      }
      case Kind::kBool:
        if (value == "true" || value == "1")
          o->*(f.b) = true;
        else if (value == "false" || value == "0")
          o->*(f.b) = false;
        else
          return Bad(f.key, "expected true or false, got '" + value + "'");
        return Status::Ok();
      case Kind::kString:
        o->*(f.s) = value;
        return Status::Ok();
    }
  }
  std::string known;
  for (const Field& f : kFields)
    known += (known.empty() ? "" : ", ") + std::string(f.key);
  return Status::InvalidArgument("train." + key +
                                 ": unknown key (known: " + known + ")");
}

Status ApplyTrainOverrides(const std::map<std::string, std::string>& kv,
                           TrainOptions* o) {
  for (const auto& [k, v] : kv)
    GAMATR_RETURN_IF_ERROR(ApplyTrainOverride(k, v, o));
  return Status::Ok();
}

std::string DescribeTrainOptions(const TrainOptions& o) {
  std::ostringstream os;
  os.precision(17);
  for (const Field& f : kFields) {
    os << f.key << "=";
    switch (f.kind) {
      case Kind::kInt:
        os << o.*(f.i);
        break;
      case Kind::kDouble:
        os << o.*(f.d);
        break;
      case Kind::kBool:
        os << (o.*(f.b) ? "true" : "false");
        break;
      case Kind::kString:
        os << o.*(f.s);
        break;
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace gamatr::rl
