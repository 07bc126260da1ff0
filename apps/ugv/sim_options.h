#pragma once
// The --mission, --controller (or --controllers), --plant, --seed and --settings options
// shared by simulate, compare, montecarlo and sitl, their help texts generated
// from the mission and controller registries, and their resolution.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include <optional>

#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/simulator.h"

namespace ugv::cli {

/// Which of the options a command takes, and what its plant and seed do.
struct MissionOptionSpec {
  bool mission_required = true;  ///< false: MissionFlags::mission is the (shown) default
  bool mission_sets = false;     ///< --mission also takes a set (MissionsFromFlags)
  bool controller_list = false;  ///< --controllers LIST instead of --controller NAME
  bool plant = true;             ///< false: no --plant (the command chooses the plant)
  std::string plant_help = "MODEL.json | twin (default as for simulate)";
  std::string seed_help = "Seed of the plant's and sensors' noise";
};

/// The values of the options; the defaults are the options' defaults.
struct MissionFlags {
  std::string mission;             ///< a built-in mission name, FILE.yaml or (mission_sets) a set
  std::string controller = "smc";  ///< a name, or comma-separated names (controller_list)
  std::string plant;               ///< MODEL.json | twin; empty: DefaultPlantSpec()
  std::uint64_t seed = 1;
  std::string settings;  ///< a settings YAML (sim/gnc_settings.h); empty: none
  MissionOptionSpec spec;  ///< set by AddMissionOptions
  const CLI::Option* controller_option = nullptr;  ///< set by AddMissionOptions
};

/// "obstacle-free | obstacles | real | FILE.yaml" (BuiltinMissionNames()), with the
/// sets' syntax (MissionSets()) before FILE.yaml when `sets`.
std::string MissionHelp(bool sets = false);
/// "smc | smc-listing | pid" (ControllerNames()).
std::string ControllerHelp();

/// Adds --mission, --controller or --controllers, --plant (unless
/// spec.plant is false), --seed and --settings, in that order.
void AddMissionOptions(CLI::App& app, MissionFlags& flags, const MissionOptionSpec& spec = {});

/// The mission of --mission (built-in name or file) with --settings applied, and
/// MissionWarnings on stderr as "ugv COMMAND: warning: ..."; a set name is an InputError.
Mission MissionFromFlags(const std::string& command, const MissionFlags& flags);
/// The missions of --mission (ResolveMissionSet), --settings applied to each,
/// warnings as MissionFromFlags.
std::vector<Mission> MissionsFromFlags(const std::string& command, const MissionFlags& flags);
/// True when --mission names a set (the commands then report per mission and a total).
bool MissionIsSet(const MissionFlags& flags);
/// The controller names of --controller / --controllers (without them, the
/// controller of --settings); an unknown (or, for a list, no) name, or a
/// --controller other than the one --settings is for, throws InputError naming the
/// option, before any run.
std::vector<std::string> ControllersFromFlags(const MissionFlags& flags);
/// The plant of --plant (empty, or without the option: DefaultPlantSpec()); a
/// missing model file throws InputError naming the option.
PlantSpec PlantFromFlags(const MissionFlags& flags);
/// Controller (the first of a list), plant and seed for RunMission.
SimOptions SimOptionsFromFlags(const MissionFlags& flags);
/// The file of --settings, errors prefixed with the option; nullopt without it.
std::optional<GncSettings> SettingsFromFlags(const MissionFlags& flags);

}  // namespace ugv::cli
