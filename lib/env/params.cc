#include "env/params.h"

#include <cmath>
#include <sstream>

#include "common/fields.h"

namespace gamatr::env {
namespace {

using Field = FieldRef<EnvParams>;

const std::vector<Field>& Fields() {
#define GAMATR_INT(name) Field::Int(#name, &EnvParams::name)
#define GAMATR_DBL(name) Field::Double(#name, &EnvParams::name)
#define GAMATR_BOOL(name) Field::Bool(#name, &EnvParams::name)
#define GAMATR_STR(name) Field::String(#name, &EnvParams::name)
  static const std::vector<Field> kFields = {
      GAMATR_INT(M),
      GAMATR_INT(N),
      GAMATR_DBL(area_half_m),
      GAMATR_DBL(z_min_m),
      GAMATR_DBL(z_max_m),
      GAMATR_DBL(P_total_dBm),
      GAMATR_DBL(B_total_Hz),
      GAMATR_DBL(f_c),
      GAMATR_DBL(c),
      GAMATR_DBL(eta_LoS_dB),
      GAMATR_DBL(n0),
      GAMATR_DBL(b_min_Hz),
      GAMATR_DBL(p_min_frac),
      GAMATR_DBL(alpha),
      GAMATR_DBL(c1),
      GAMATR_DBL(c2),
      GAMATR_DBL(lambda),
      GAMATR_DBL(v_uav_max),
      GAMATR_DBL(v_gu_min),
      GAMATR_DBL(v_gu_max),
      GAMATR_DBL(decision_interval_s),
      GAMATR_DBL(dt_s),
      GAMATR_INT(T_max),
      GAMATR_BOOL(random_order),
      GAMATR_STR(reward),
      GAMATR_BOOL(obs_margin),
      GAMATR_BOOL(obs_log_distance),
  };
#undef GAMATR_INT
#undef GAMATR_DBL
#undef GAMATR_BOOL
#undef GAMATR_STR
  return kFields;
}

// The counter layout of the random generator gives entities 16 bits.
constexpr int kMaxEntities = 65535;

Status Bad(const char* field, const std::string& why) {
  return Status::InvalidArgument(std::string(field) + ": " + why);
}

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

double EnvParams::PTotalW() const {
  return 1e-3 * std::pow(10.0, P_total_dBm / 10.0);
}

int EnvParams::SubSteps() const {
  int n = static_cast<int>(std::lround(decision_interval_s / dt_s));
  return n < 1 ? 1 : n;
}

Status EnvParams::Validate() const {
  if (M < 1) return Bad("M", "must be >= 1 (got " + std::to_string(M) + ")");
  if (N < M) {
    return Bad("N", "must be >= M (M=" + std::to_string(M) +
                        ", N=" + std::to_string(N) + ")");
  }
  if (N + M > kMaxEntities) {
    return Bad("N", "M + N must be <= " + std::to_string(kMaxEntities));
  }
  auto finite = [](double v) { return std::isfinite(v); };
  for (const Field& f : Fields()) {
    if (f.kind == Field::Kind::kDouble && !finite(this->*(f.d))) {
      return Bad(f.key, "must be a finite number");
    }
  }
  if (!(area_half_m > 0))
    return Bad("area_half_m", "must be > 0 (got " + Num(area_half_m) + ")");
  if (!(z_min_m >= 0))
    return Bad("z_min_m", "must be >= 0 (got " + Num(z_min_m) + ")");
  if (z_min_m > z_max_m) {
    return Bad("z_min_m", "must be <= z_max_m (z_min_m=" + Num(z_min_m) +
                              ", z_max_m=" + Num(z_max_m) + ")");
  }
  if (!(B_total_Hz > 0))
    return Bad("B_total_Hz", "must be > 0 (got " + Num(B_total_Hz) + ")");
  if (!(f_c > 0)) return Bad("f_c", "must be > 0 (got " + Num(f_c) + ")");
  if (!(c > 0)) return Bad("c", "must be > 0 (got " + Num(c) + ")");
  if (!(n0 > 0)) return Bad("n0", "must be > 0 (got " + Num(n0) + ")");
  if (!(b_min_Hz >= 0))
    return Bad("b_min_Hz", "must be >= 0 (got " + Num(b_min_Hz) + ")");
  if (!(p_min_frac >= 0 && p_min_frac <= 1)) {
    return Bad("p_min_frac", "must be in [0, 1] (got " + Num(p_min_frac) + ")");
  }
  if (!(alpha >= 0))
    return Bad("alpha", "must be >= 0 (got " + Num(alpha) + ")");
  if (!(c1 >= 0)) return Bad("c1", "must be >= 0 (got " + Num(c1) + ")");
  if (!(c2 >= 0)) return Bad("c2", "must be >= 0 (got " + Num(c2) + ")");
  if (std::fabs(c1 + c2 - 1.0) > 1e-9) {
    return Bad("c1", "c1 + c2 must be 1 (got " + Num(c1 + c2) + ")");
  }
  if (!(lambda >= 0))
    return Bad("lambda", "must be >= 0 (got " + Num(lambda) + ")");
  if (!(v_uav_max >= 0))
    return Bad("v_uav_max", "must be >= 0 (got " + Num(v_uav_max) + ")");
  if (!(v_gu_min >= 0))
    return Bad("v_gu_min", "must be >= 0 (got " + Num(v_gu_min) + ")");
  if (v_gu_min > v_gu_max) {
    return Bad("v_gu_min", "must be <= v_gu_max (got " + Num(v_gu_min) + " > " +
                               Num(v_gu_max) + ")");
  }
  if (!(decision_interval_s > 0)) {
    return Bad("decision_interval_s",
               "must be > 0 (got " + Num(decision_interval_s) + ")");
  }
  if (!(dt_s > 0) || dt_s > decision_interval_s) {
    return Bad("dt_s",
               "must be in (0, decision_interval_s] (got " + Num(dt_s) + ")");
  }
  if (T_max < 1)
    return Bad("T_max", "must be >= 1 (got " + std::to_string(T_max) + ")");
  if (reward != "paper" && reward != "system")
    return Bad("reward", "must be paper or system (got '" + reward + "')");
  return Status::Ok();
}

std::vector<std::string> PresetNames() {
  return {"paper-2x8", "paper-3x9", "paper-4x16"};
}

Status ApplyPreset(const std::string& name, EnvParams* p) {
  if (name == "paper-2x8") {
    p->M = 2;
    p->N = 8;
    return Status::Ok();
  }
  if (name == "paper-3x9") {
    p->M = 3;
    p->N = 9;
    return Status::Ok();
  }
  if (name == "paper-4x16") {
    p->M = 4;
    p->N = 16;
    return Status::Ok();
  }
  std::string known;
  for (const auto& n : PresetNames()) known += (known.empty() ? "" : ", ") + n;
  return Status::InvalidArgument("scenario: unknown preset '" + name +
                                 "' (known: " + known + ")");
}

Status ApplyOverride(const std::string& key, const std::string& value,
                     EnvParams* p) {
  return ApplyField(Fields(), "", key, value, p);
}

Status ApplyOverrides(const std::map<std::string, std::string>& kv,
                      EnvParams* p) {
  for (const auto& [k, v] : kv) GAMATR_RETURN_IF_ERROR(ApplyOverride(k, v, p));
  return Status::Ok();
}

Status MakeParams(const std::string& preset,
                  const std::map<std::string, std::string>& overrides,
                  EnvParams* p) {
  EnvParams out;
  GAMATR_RETURN_IF_ERROR(ApplyPreset(preset, &out));
  GAMATR_RETURN_IF_ERROR(ApplyOverrides(overrides, &out));
  GAMATR_RETURN_IF_ERROR(out.Validate());
  *p = out;
  return Status::Ok();
}

std::vector<std::string> ParamKeys() { return FieldKeys(Fields()); }

std::string DescribeParams(const EnvParams& p) {
  return DescribeFields(Fields(), p);
}

}  // namespace gamatr::env
