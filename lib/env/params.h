// EnvParams: every parameter of the world (SPEC section 1), with the SPEC
// defaults, scenario presets and key/value overrides.
//
// Keys are the field names below (e.g. "B_total_Hz", "M"). A preset sets M
// and N; overrides then change any field; Validate() checks the result once.
// Thread safety: plain value type.
#ifndef GAMATR_ENV_PARAMS_H_
#define GAMATR_ENV_PARAMS_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/status.h"

namespace gamatr::env {

struct EnvParams {
  int M = 2;                   // UAV base stations (agents), >= 1
  int N = 8;                   // ground users, >= M
  double area_half_m = 100.0;  // x, y in [-area_half_m, area_half_m]
  double z_min_m = 10.0;       // UAV altitude bounds
  double z_max_m = 100.0;
  double P_total_dBm = 10.0;  // transmit power per UAV
  double B_total_Hz = 30e6;   // bandwidth per UAV
  double f_c = 2e9;           // carrier frequency, Hz
  double c = 299792458.0;     // speed of light, m/s
  double eta_LoS_dB = 1.0;    // additional LoS loss
  double n0 = 1e-17;          // noise power spectral density, W/Hz
  double b_min_Hz = 0.1e6;    // minimum bandwidth per paired GU
  double p_min_frac = 0.01;   // minimum power per paired GU / P_total
  double alpha = 2.0;         // distance exponent, options 3 and 4
  double c1 = 0.5;            // option 4: weight of the distance share
  double c2 = 0.5;            // option 4: weight of the random share
  double lambda = 0.5;        // std-regularisation coefficient
  double v_uav_max = 20.0;    // m/s, per axis
  double v_gu_min = 0.0;      // GU speed ~ U[v_gu_min, v_gu_max], m/s
  double v_gu_max = 10.0;
  double decision_interval_s = 1.0;
  double dt_s = 0.1;          // integration sub-step
  int T_max = 1000;           // steps per episode
  bool random_order = false;  // random pairing order per step
  // "paper": each UAV's reward is the mean minus lambda times the std of the
  // rates of its own GUs (SPEC section 1). "system": every UAV gets the
  // same reward, the mean minus lambda times the std over all N GUs (the
  // cooperative game).
  std::string reward = "paper";
  bool system_reward() const { return reward == "system"; }
  // Adds a seventh field to every GU's block of the observation: how much
  // nearer the observing UAV is to the GU than every UAV after it in this
  // step's order (by their last broadcasts), tanh'd in units of one step's
  // reach (see ObsLayout). Off by default: the observation stays the
  // paper's.
  bool obs_margin = false;
  // Adds a field to every GU's block (after the margin, if both): the log
  // of the distance from the observing UAV to the GU (3-D, the GU on the
  // ground) in units of one step's reach, halved: log(d / r) / 2. A
  // softmax over the GU blocks (train.vel_pool) then weighs the GUs by a
  // power of their distance, as the gradient of the rates does. Off by
  // default.
  bool obs_log_distance = false;

  // Checks every field; the message names the first bad field.
  Status Validate() const;

  // Derived quantities.
  double PTotalW() const;  // P_total in watts
  int SubSteps() const;    // decision_interval_s / dt_s, >= 1
};

// Names of the presets: "paper-2x8", "paper-3x9", "paper-4x16".
std::vector<std::string> PresetNames();

// Sets M and N of `params` from a preset name; other fields untouched.
Status ApplyPreset(const std::string& name, EnvParams* params);

// Sets one field from its text form. Unknown key or unparsable value is an
// error naming the key.
Status ApplyOverride(const std::string& key, const std::string& value,
                     EnvParams* params);

// Applies all overrides in order (a std::map iterates keys in order; keys are
// distinct fields, so order does not matter).
Status ApplyOverrides(const std::map<std::string, std::string>& kv,
                      EnvParams* params);

// Builds parameters from a preset plus overrides, then validates.
Status MakeParams(const std::string& preset,
                  const std::map<std::string, std::string>& overrides,
                  EnvParams* params);

// All accepted keys, in declaration order.
std::vector<std::string> ParamKeys();

// "key=value" lines of every field, for logs and run records.
std::string DescribeParams(const EnvParams& params);

}  // namespace gamatr::env

#endif  // GAMATR_ENV_PARAMS_H_
