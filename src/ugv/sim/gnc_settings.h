#pragma once
// A guidance-and-control settings file (docs/tuning.md): a controller by name with
// its settings, and APF parameters, as `ugv tune` writes them and `simulate`,
// `montecarlo`, `sitl`, the companion and the ROS nodes read them:
//
//   version: 1
//   controller: smc                  # a registered controller (ControllerNames())
//   controller_settings: {q1: 0.3, eps2: 0.02}   # any of its parameter table; others keep defaults
//   apf: {k_att: 1.2, rho0_m: 0.9}   # any of ApfParameterTable(); others keep the mission's
//
// Applied to a mission, the APF keys given override the mission's `apf` and the
// controller settings override the mission's `controllers: <name>` entry key by key.

#include <optional>
#include <string>
#include <vector>

#include "ugv/control/controller.h"
#include "ugv/guidance/apf.h"
#include "ugv/sim/mission.h"

namespace ugv {

/// A settings file as read: the controller's name and the values it overrides, each
/// checked against the controller's and the APF's parameter tables.
struct GncSettings {
  std::string controller;
  ControllerSettings controller_settings;
  ControllerSettings apf;  ///< APF parameters by name (ApfParameterTable)
};

/// The typed settings of one mission: a controller with every parameter resolved and
/// the APF gains, checked. What a run, a tuning candidate or a node uses.
struct GncConfig {
  ControllerConfig controller;
  ApfParams apf;
};

/// The APF parameters by name, as in a mission file's `apf` mapping (ApfParameterTable):
/// k_att, d_m, eta, rho0_m, v_max_m_s, theta_rad, h, min_distance_m.
std::vector<std::string> ApfSettingNames();
/// `p` with the named parameters set; throws InputError "<where>: apf: unknown setting ..."
/// or for a value out of range.
ApfParams WithApfSettings(ApfParams p, const ControllerSettings& apf, const std::string& where);
/// The named parameters of `p`.
ControllerSettings ApfSettings(const ApfParams& p);

/// Reads a settings file; strict (unknown keys are errors naming file and line),
/// and the controller name, its settings and the APF values are checked.
GncSettings LoadGncSettings(const std::string& path);
/// YAML text loadable by LoadGncSettings; `comment` (may be multi-line) goes on top as `# ` lines.
std::string GncSettingsToYaml(const GncSettings& s, const std::string& comment = "");
/// The mission with the settings applied (see above); `where` names the settings' source.
Mission ApplyGncSettings(Mission m, const GncSettings& s, const std::string& where);
/// The mission's APF values and `controller` resolved for it (MissionController).
GncConfig ResolveGnc(const Mission& m, const std::string& controller);

/// The controller a program runs: `requested` when the user named one (`given`),
/// else the settings file's when there is one, else `requested`. A named one other
/// than the file's throws InputError "<option> X: <settings_source> is for controller 'Y'"
/// (settings_source: how the caller names the file, e.g. its option and path).
std::string ChooseController(const std::string& requested, bool given,
                             const std::optional<GncSettings>& settings,
                             const std::string& settings_source, const std::string& option);

}  // namespace ugv
