#pragma once
// The --mission, --controller (or --controllers), --plant, --seed and --settings options
// shared by simulate, compare, montecarlo and sitl, their help texts generated
// from the mission and controller registries, and their resolution.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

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
  bool parameter_help = false;  ///< the help footer lists every parameter table (ugv tune)
  bool navigation = false;      ///< --planner NAME and --map FILE.yaml (NavigationFromFlags)
};

/// The values of the options; the defaults are the options' defaults.
struct MissionFlags {
  std::string mission;             ///< a built-in mission name, FILE.yaml or (mission_sets) a set
  std::string controller = "smc";  ///< a name, or comma-separated names (controller_list)
  std::string plant;               ///< MODEL.json | twin; empty: DefaultPlantSpec()
  std::uint64_t seed = 1;
  std::string settings;    ///< a settings YAML (sim/gnc_settings.h); empty: none
  std::string planner;     ///< --planner: grid | none; empty: each mission's own
  std::string estimate;    ///< --estimate: odometry | ekf; empty: each mission's own
  std::string map;         ///< --map FILE.yaml; empty: each mission's own
  MissionOptionSpec spec;  ///< set by AddMissionOptions
  const CLI::Option* controller_option = nullptr;  ///< set by AddMissionOptions
};

/// "obstacle-free | obstacles | real | FILE.yaml" (BuiltinMissionNames()), with the
/// sets' syntax (MissionSets()) before FILE.yaml when `sets`.
std::string MissionHelp(bool sets = false);
/// "smc | smc-listing | pid" (ControllerNames()).
std::string ControllerHelp();
/// Every controller's parameter table, then the APF's (ParameterTable::Help): name, unit,
/// default, range, default tuning bounds, meaning.
std::string ParameterTablesHelp();

/// Adds --mission, --controller or --controllers, --plant (unless
/// spec.plant is false), --seed and --settings, in that order, then --planner, --estimate and --map
/// when spec.navigation.
void AddMissionOptions(CLI::App& app, MissionFlags& flags, const MissionOptionSpec& spec = {});

/// The file of --settings, read and checked; nullopt without it. A command reads it once
/// and hands the result to the functions below.
std::optional<GncSettings> SettingsFromFlags(const MissionFlags& flags);
/// True when --mission names a set (the commands then report per mission and a total).
bool MissionIsSet(const MissionFlags& flags);
/// The controller names of --controller / --controllers (without them, the
/// controller of `settings`); an unknown (or, for a list, no) name, or a
/// --controller other than the one `settings` is for, throws InputError naming the
/// option, before any run.
std::vector<std::string> ControllersFromFlags(const MissionFlags& flags,
                                              const std::optional<GncSettings>& settings);
/// The plant of --plant (empty, or without the option: DefaultPlantSpec()); a
/// missing model file throws InputError naming the option.
PlantSpec PlantFromFlags(const MissionFlags& flags);

/// --planner and --map applied to each mission (the map loaded once; a mission the map
/// makes impossible, e.g. its start on an occupied cell, is an InputError naming --map).
/// The planning world is built where the mission runs (once for every run of a
/// Monte-Carlo campaign or a tuning), so a large set does not hold every costmap at once.
void NavigationFromFlags(const MissionFlags& flags, std::vector<Mission>& missions);

/// What simulate, compare, montecarlo and sitl run: the options resolved once, the
/// settings file read once (errors in the order: mission, settings, controller, plant).
struct SimSetup {
  std::vector<Mission> missions;         ///< --mission, --settings applied
  bool mission_set = false;              ///< MissionIsSet
  std::vector<std::string> controllers;  ///< ControllersFromFlags
  SimOptions options;                    ///< the first controller, the plant, the seed
};
/// The missions of --mission (ResolveMissionSet; `single_mission`: ResolveMission, a set
/// is an InputError), --settings applied to each, MissionWarnings on stderr as
/// "ugv COMMAND: warning: ...".
SimSetup SetupFromFlags(const std::string& command, const MissionFlags& flags,
                        bool single_mission = false);

}  // namespace ugv::cli
