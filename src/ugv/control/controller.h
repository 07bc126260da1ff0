#pragma once
// The controller role (docs/simulation.md, "One controller interface"): one small interface so that SMC,
// PID and future controllers swap by name everywhere (simulator, companion
// process, ROS node), as Nav2's controller plugins do.
//
// Every implementation is a thin shell around a pure step function
//   (params, state, input) -> (output, next state)
// with no heap allocation and no hidden inputs (no clock, no globals), so a
// recorded input sequence replays to bit-identical outputs whoever calls it.
//
// Actuation (thesis §3.2.3 and the Appendix A listing), shared by all:
//   PWM_L = 20000 (v_c - omega_c),  PWM_R = 20000 (v_c + omega_c),  each clipped to +-20000 us.
// v_c and omega_c are the controller's (saturated) commands; as in the listing
// they are duty-like quantities mapped straight to PWM (omega_c is not integrated).

#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ugv/core/pose.h"
#include "ugv/model/plant.h"

namespace ugv {

/// What a controller sees at one sample (navigation estimate + APF references).
struct ControllerInput {
  Pose2 pose;                ///< estimated pose (x_r, y_r, psi_r)
  double v_m_s = 0.0;        ///< body-frame forward speed v_r
  double omega_rad_s = 0.0;  ///< yaw rate omega_r
  Vec2 velocity_world_m_s;   ///< world-frame velocity (v_x, v_y); kept for the listing's interface
  double v_ref_m_s = 0.0;    ///< V_d from guidance
  double psi_ref_rad = 0.0;  ///< psi_d from guidance
};

/// What a controller is doing (logs, and the explanation of a mission's end).
enum class ControlMode : unsigned char { kTrack, kTurnInPlace };

/// Internal quantities for logs and plots; zero where a controller has no such notion.
struct ControllerDiagnostics {
  double x_e_m = 0.0, y_e_m = 0.0, psi_e_rad = 0.0;  ///< tracking error in the robot frame
  double s1 = 0.0, s2 = 0.0;                         ///< sliding surfaces (SMC)
  double v_unsat = 0.0, omega_unsat = 0.0;           ///< commands before saturation
  bool v_saturated = false, omega_saturated = false, pwm_clipped = false;
  bool denominator_guarded = false;  ///< SMC: 1 + x_e v_d / D was near zero
  ControlMode mode = ControlMode::kTrack;
  bool Saturated() const { return v_saturated || omega_saturated || pwm_clipped; }
};

struct ControllerOutput {
  double v_cmd = 0.0;      ///< v_c after saturation
  double omega_cmd = 0.0;  ///< omega_c after saturation
  PwmCommand pwm;          ///< mapped and clipped PWM [us]
  ControllerDiagnostics diag;
};

/// Actuation limits and mapping shared by all controllers.
struct ActuationParams {
  double v_min = 0.0;             ///< lower saturation of v_c (listing: 0)
  double v_max = 0.45;            ///< upper saturation of v_c (listing: 0.45, i.e. 45 % duty)
  double omega_max = 0.10;        ///< |omega_c| saturation (listing: 0.10)
  double pwm_scale_us = 20000.0;  ///< PWM per unit command (the PWM period)
  double pwm_limit_us = 20000.0;  ///< |PWM| clip
};

/// Applies PWM_L = scale (v - w), PWM_R = scale (v + w) with clipping; sets diag->pwm_clipped.
/// Inline: it is part of every controller step.
inline PwmCommand MapToPwm(const ActuationParams& a, double v_cmd, double omega_cmd,
                           ControllerDiagnostics* diag) {
  const double left = a.pwm_scale_us * (v_cmd - omega_cmd);
  const double right = a.pwm_scale_us * (v_cmd + omega_cmd);
  PwmCommand pwm{std::clamp(left, -a.pwm_limit_us, a.pwm_limit_us),
                 std::clamp(right, -a.pwm_limit_us, a.pwm_limit_us)};
  if (diag != nullptr) diag->pwm_clipped = pwm.left_us != left || pwm.right_us != right;
  return pwm;
}

/// Numeric settings by name, as a ROS parameter server, a YAML file or a CLI would give them.
using ControllerSettings = std::map<std::string, double>;

class Controller {
 public:
  virtual ~Controller() = default;
  /// "smc", "smc-listing", "pid", ...
  virtual std::string Name() const = 0;
  /// Overrides parameters by name (see SettingNames()); throws InputError naming an
  /// unknown key or a value out of range. Keys not given keep their current values.
  /// Also resets the state.
  virtual void Configure(const ControllerSettings& settings) = 0;
  /// The current parameters by name (what Configure accepts).
  virtual ControllerSettings Settings() const = 0;
  /// Back to the initial state (as at the start of a mission).
  virtual void Reset() = 0;
  /// One sample: allocation-free, deterministic.
  virtual ControllerOutput Compute(const ControllerInput& in) = 0;
  virtual std::unique_ptr<Controller> Clone() const = 0;
};

/// One controller of the registry (docs/simulation.md, "Adding a controller").
struct ControllerEntry {
  std::string name;     ///< what MakeController, --controller and ~controller accept
  std::string summary;  ///< one line for help texts
  /// The controller with its defaults for the loop's sample time; its Name() is `name`.
  std::function<std::unique_ptr<Controller>(double sample_time_s)> make;
};

/// The controller called `name` ("smc", "smc-listing", "pid", or any other
/// registered one) with defaults, then `settings` applied. Throws InputError
/// for an unknown name (listing the known ones).
std::unique_ptr<Controller> MakeController(const std::string& name,
                                           const ControllerSettings& settings = {},
                                           double sample_time_s = 0.1);
/// The names MakeController accepts: the built-in controllers (one line each
/// in controller.cpp, each defined in its own files), then the registered ones.
std::vector<std::string> ControllerNames();
/// Every registered controller, in the order of ControllerNames().
std::vector<ControllerEntry> RegisteredControllers();
/// Adds a controller (from a program or a test, at start-up, before other
/// threads make controllers); throws InputError for an empty name, a name
/// already taken or no `make`.
void RegisterController(ControllerEntry entry);

}  // namespace ugv

namespace ugv::detail {
/// A named parameter field, for the Configure/Settings implementations.
struct SettingField {
  const char* name;
  double* value;
};
/// Writes `settings` into `fields`; throws InputError "<who>: unknown setting 'x' (known: ...)"
/// or for a non-finite value.
void ApplySettings(const ControllerSettings& settings, const SettingField* fields,
                   std::size_t count, const std::string& who);
ControllerSettings ReadSettings(const SettingField* fields, std::size_t count);

/// Controller::Configure for a parameter struct: `current` with `settings` applied
/// through `fields(params)` (a std::array of SettingField), then `validate(params)`.
template <class Params, class FieldsFn, class ValidateFn>
Params ConfiguredParams(const Params& current, const ControllerSettings& settings,
                        FieldsFn fields, ValidateFn validate, const std::string& who) {
  Params p = current;
  const auto f = fields(p);
  ApplySettings(settings, f.data(), f.size(), who);
  validate(p);
  return p;
}
/// Controller::Settings for a parameter struct (see ConfiguredParams).
template <class Params, class FieldsFn>
ControllerSettings SettingsOf(Params p, FieldsFn fields) {
  const auto f = fields(p);
  return ReadSettings(f.data(), f.size());
}
}  // namespace ugv::detail
