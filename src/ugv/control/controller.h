#pragma once
// The controller role (docs/simulation.md, "One controller interface"): one small interface so that
// SMC, PID and future controllers swap by name everywhere (simulator, companion process, ROS node),
// as Nav2's controller plugins do.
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
#include <optional>
#include <string>
#include <vector>

#include "ugv/core/parameter_table.h"
#include "ugv/core/pose.h"
#include "ugv/core/registry.h"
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

/// The first field of `in` that no ground robot's estimator gives — not finite, a
/// position beyond 10^6 m, a speed beyond 100 m/s, a rate beyond 100 rad/s, an angle
/// beyond 10^6 rad (where the laws' arithmetic loses every digit) — as
/// "v_m_s = 1e+300 is out of range (|v_m_s| <= 100 m/s)", named as the CSV columns and
/// ROS fields name it (x_m, y_m, psi_rad, v_m_s, omega_rad_s, vx_world_m_s,
/// vy_world_m_s, v_ref_m_s, psi_ref_rad); nothing when every field is plausible.
std::optional<std::string> ImplausibleControllerInput(const ControllerInput& in);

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

/// Actuation limits and mapping shared by all controllers. These defaults are those of the
/// actuation rows of every controller's parameter table (ActuationRows).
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

/// Numeric settings by name, as a ROS parameter server, a YAML file or a CLI would give them:
/// overrides of a controller's parameter table (ControllerEntry::parameters).
using ControllerSettings = NamedValues;

class Controller {
 public:
  virtual ~Controller() = default;
  /// "smc", "smc-listing", "pid", ...
  virtual std::string Name() const = 0;
  /// Overrides parameters by name (the names of its parameter table); throws InputError
  /// naming an unknown key or a value out of range. Keys not given keep their current
  /// values. Also resets the state.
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
  /// Its parameters (owner: `name`): names, units, defaults, ranges, tuning bounds, help.
  std::shared_ptr<const ParameterTable> parameters;
  /// The controller with `values` (complete, checked, resolved against `parameters`);
  /// its Name() is `name`.
  std::function<std::unique_ptr<Controller>(const ParameterValues& values)> make;
};

/// The registry's traits (core/registry.h): the built-in controllers, in the order
/// help texts list them, each defined in its own files.
struct ControllerTraits {
  using Entry = ControllerEntry;
  static constexpr const char* kWhat = "controller";
  static std::string NameOf(const Entry& e) { return e.name; }
  /// A `make` and a parameter table owned by the entry's name.
  static void Check(const Entry& e);
  static std::vector<Entry> BuiltIn();
};
using ControllerRegistry = Registry<ControllerTraits>;

/// The controller called `name`; throws InputError "<where>: unknown controller 'x'
/// (known: smc, ...)" (no prefix when `where` is empty).
ControllerEntry FindController(const std::string& name, const std::string& where = "");

/// A controller chosen by name with every parameter resolved and checked (typed
/// settings): what the simulator, the companion, the tuner and the ROS nodes run.
struct ControllerConfig {
  std::string controller;      ///< a registered name
  ParameterValues parameters;  ///< every parameter of its table, in table order
  bool operator==(const ControllerConfig& o) const = default;
};

/// `name`'s defaults at the loop's sample time with `settings` over them, checked
/// without making a controller. Throws InputError prefixed with `where` for an
/// unknown controller (listing the known ones), an unknown setting (listing its
/// names), or a value out of range.
ControllerConfig ResolveController(const std::string& name, const ControllerSettings& settings = {},
                                   double sample_time_s = 0.1, const std::string& where = "");
/// The controller of a resolved configuration.
std::unique_ptr<Controller> MakeController(const ControllerConfig& config);
/// MakeController(ResolveController(name, settings, sample_time_s)).
std::unique_ptr<Controller> MakeController(const std::string& name,
                                           const ControllerSettings& settings = {},
                                           double sample_time_s = 0.1);
/// The names MakeController accepts: the built-in controllers (ControllerTraits::BuiltIn),
/// then the registered ones.
std::vector<std::string> ControllerNames();
/// Every registered controller, in the order of ControllerNames().
std::vector<ControllerEntry> RegisteredControllers();
/// Adds a controller (from a program or a test, at start-up, before other
/// threads make controllers); throws InputError for an empty name, a name
/// already taken, no `make` or no parameter table (or one of another name).
void RegisterController(ControllerEntry entry);

/// The parameter rows every controller with the shared actuation mapping has:
/// v_min, v_max, omega_max, pwm_scale_us and (with_limit) pwm_limit_us, with the
/// defaults of ActuationParams, bound to `Params::actuation`.
template <class Params>
std::vector<typename BoundParameterTable<Params>::Row> ActuationRows(bool with_limit) {
  const ActuationParams d;
  std::vector<typename BoundParameterTable<Params>::Row> rows = {
      {{"v_min", "duty", d.v_min, AnyValue(), kNotTuned, "lower saturation of v_c"},
       &FieldOf<&Params::actuation, &ActuationParams::v_min>},
      {{"v_max", "duty", d.v_max, AnyValue(), kNotTuned, "upper saturation of v_c (> v_min)"},
       &FieldOf<&Params::actuation, &ActuationParams::v_max>},
      {{"omega_max", "duty", d.omega_max, Above(0), kNotTuned, "|omega_c| saturation"},
       &FieldOf<&Params::actuation, &ActuationParams::omega_max>},
      {{"pwm_scale_us", "us", d.pwm_scale_us, Above(0), kNotTuned, "PWM per unit command"},
       &FieldOf<&Params::actuation, &ActuationParams::pwm_scale_us>}};
  if (with_limit)
    rows.push_back({{"pwm_limit_us", "us", d.pwm_limit_us, Above(0), kNotTuned, "|PWM| clip"},
                    &FieldOf<&Params::actuation, &ActuationParams::pwm_limit_us>});
  return rows;
}
/// The relation of the actuation rows: v_max > v_min.
ParameterRelation ActuationRelation();

}  // namespace ugv
