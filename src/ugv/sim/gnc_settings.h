#pragma once
// A guidance-and-control settings file (docs/tuning.md): a controller by name with
// its settings, and APF parameters, as `ugv tune` writes them and `simulate`,
// `montecarlo`, `sitl`, the companion and the ROS nodes read them:
//
//   version: 1
//   controller: smc                  # a registered controller (ControllerNames())
//   controller_settings: {q1: 0.3, eps2: 0.02}   # any of its Settings(); others keep their defaults
//   apf: {k_att: 1.2, rho0_m: 0.9}   # any of ApfSettingNames(); others keep the mission's values
//
// Applied to a mission, the APF keys given override the mission's `apf` and the
// controller settings override the mission's `controllers: <name>` entry key by key.

#include <array>
#include <string>
#include <vector>

#include "ugv/control/controller.h"
#include "ugv/guidance/apf.h"
#include "ugv/sim/mission.h"

namespace ugv {

struct GncSettings {
  std::string controller;
  ControllerSettings controller_settings;
  ControllerSettings apf;  ///< APF parameters by name (ApfSettingNames())
};

/// The APF parameters by name, as in a mission file's `apf` mapping:
/// k_att, d_m, eta, rho0_m, v_max_m_s, theta_rad, h, min_distance_m.
std::vector<std::string> ApfSettingNames();
/// `p` with the named parameters set; throws InputError "<where>: unknown APF parameter ..."
/// or for a value out of range (ValidateApfParams).
ApfParams WithApfSettings(ApfParams p, const ControllerSettings& apf, const std::string& where);
/// The named parameters of `p`.
ControllerSettings ApfSettings(const ApfParams& p);
/// The names and fields behind ApfSettingNames (one list for settings files and mission files).
std::array<detail::SettingField, 8> ApfSettingFields(ApfParams& p);

/// Reads a settings file; strict (unknown keys are errors naming file and line),
/// and the controller name, its settings and the APF values are checked.
GncSettings LoadGncSettings(const std::string& path);
/// YAML text loadable by LoadGncSettings; `comment` (may be multi-line) goes on top as `# ` lines.
std::string GncSettingsToYaml(const GncSettings& s, const std::string& comment = "");
/// The mission with the settings applied (see above); `where` names the settings' source.
Mission ApplyGncSettings(Mission m, const GncSettings& s, const std::string& where);

}  // namespace ugv
