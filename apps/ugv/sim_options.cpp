#include "sim_options.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

#include "command.h"
#include "ugv/control/controller.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission_navigation.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/navigation_estimate.h"

namespace ugv::cli {
namespace {

std::string Join(const std::vector<std::string>& names, const char* separator) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : separator) + n;
  return s;
}

const char* ControllerFlag(const MissionFlags& f) {
  return f.spec.controller_list ? "--controllers" : "--controller";
}

}  // namespace

std::string MissionHelp(bool sets) {
  std::vector<std::string> choices = BuiltinMissionNames();
  if (sets)
    for (const MissionSetEntry& e : MissionSets()) choices.push_back(e.syntax);
  choices.push_back("FILE.yaml");
  return Join(choices, " | ");
}

std::string ControllerHelp() { return Join(ControllerNames(), " | "); }

std::string ParameterTablesHelp() {
  std::string out =
      "Parameters (a settings file's controller_settings and apf, a mission file's controllers:\n"
      "and apf:, ROS ~settings). The tuning bounds are ugv tune's default search space;\n"
      "--bounds FILE overrides them within the range.\n";
  for (const ControllerEntry& e : RegisteredControllers())
    out += fmt::format("\n{} ({}):\n{}", e.name, e.summary, e.parameters->Help());
  out += fmt::format("\napf (APF guidance):\n{}", ApfParameterTable().table()->Help());
  return out;
}

void AddMissionOptions(CLI::App& app, MissionFlags& f, const MissionOptionSpec& spec) {
  f.spec = spec;
  // The controllers with their help lines, above the common footer.
  app.footer([flag = std::string(ControllerFlag(f)), tables = spec.parameter_help] {
    std::vector<std::pair<std::string, std::string>> rows;
    for (const ControllerEntry& e : RegisteredControllers()) rows.emplace_back(e.name, e.summary);
    return ChoiceTable("Controllers (" + flag + ")", rows) +
           (tables ? "\n" + ParameterTablesHelp()
                   : std::string("\nEach controller's parameters: ugv tune --help\n"));
  });
  CLI::Option* mission = app.add_option("--mission", f.mission, MissionHelp(spec.mission_sets));
  if (spec.mission_required)
    mission->required();
  else
    mission->capture_default_str();
  if (spec.controller_list)
    f.controller_option = app.add_option("--controllers", f.controller,
                                         "Comma-separated, each one of " + ControllerHelp())
                              ->capture_default_str();
  else
    f.controller_option =
        app.add_option("--controller", f.controller, ControllerHelp())->capture_default_str();
  if (spec.plant) app.add_option("--plant", f.plant, spec.plant_help);
  app.add_option("--seed", f.seed, spec.seed_help)->capture_default_str();
  app.add_option("--settings", f.settings,
                 "Settings YAML (controller, its settings, APF gains), e.g. from ugv tune; its "
                 "controller is the default of " +
                     std::string(ControllerFlag(f)));
  if (!spec.navigation) return;
  app.add_option(
         "--planner", f.planner,
         "Global planner: grid (A* on the inflated grid, with progress checking and "
         "recoveries) | none (the APF alone); default: the mission's planner: key, else grid "
         "when the mission has obstacles or a map")
      ->check(CLI::IsMember(PlannerNames()));
  app.add_option("--estimate", f.estimate,
                 "Pose navigated on: odometry (nominal geometry) | ekf (encoders, gyro, "
                 "magnetometer); default: the mission's estimate: key, else ekf with the planner")
      ->check(CLI::IsMember(EstimateNames()));
  app.add_option("--map", f.map,
                 "Occupancy map (ROS map_server YAML + PGM/PNG): its occupied cells are "
                 "obstacles for the planner and for collisions (the planner runs unless "
                 "--planner none)");
}

void NavigationFromFlags(const MissionFlags& f, std::vector<Mission>& missions) {
  std::shared_ptr<const MapLayer> map;
  if (!f.map.empty()) {
    if (!std::filesystem::exists(f.map))
      throw InputError(fmt::format("--map {}: no such file", f.map));
    try {
      map = LoadMapLayer(f.map);
    } catch (const InputError& e) {
      throw InputError(fmt::format("--map: {}", e.what()));
    }
  }
  for (Mission& m : missions) {
    if (!f.planner.empty()) m.navigation.planner = f.planner;
    if (!f.estimate.empty()) m.navigation.estimate = f.estimate;
    if (map != nullptr) {
      m.map = map;
      m.navigation.map = f.map;
      ValidateMission(m, fmt::format("--map {}: mission {}", f.map, m.name));
    }
  }
}

std::optional<GncSettings> SettingsFromFlags(const MissionFlags& f) {
  if (f.settings.empty()) return std::nullopt;
  try {
    return LoadGncSettings(f.settings);
  } catch (const InputError& e) {
    throw InputError(fmt::format("--settings: {}", e.what()));
  }
}

namespace {
void PrintWarnings(const std::string& command, const Mission& m) {
  for (const std::string& w : MissionWarnings(m))
    std::fprintf(stderr, "ugv %s: warning: mission %s: %s\n", command.c_str(), m.name.c_str(),
                 w.c_str());
}
}  // namespace

bool MissionIsSet(const MissionFlags& f) {
  return !std::filesystem::exists(f.mission) && IsMissionSet(f.mission);
}

std::vector<std::string> ControllersFromFlags(const MissionFlags& f,
                                              const std::optional<GncSettings>& settings) {
  const bool given = f.controller_option != nullptr && f.controller_option->count() > 0;
  std::vector<std::string> names;
  if (!f.spec.controller_list)
    names = {ChooseController(f.controller, given, settings, "--settings " + f.settings,
                              "--controller")};
  else if (settings && !given)
    names = {settings->controller};
  else
    names = SplitNameList(f.controller, ControllerFlag(f));
  if (names.empty())
    throw InputError(fmt::format("{}: give at least one controller name", ControllerFlag(f)));
  for (const auto& n : names) FindController(n, ControllerFlag(f));
  return names;
}

PlantSpec PlantFromFlags(const MissionFlags& f) {
  if (f.plant.empty()) return DefaultPlantSpec();
  if (f.plant != "twin" && !std::filesystem::exists(f.plant))
    throw InputError(fmt::format("--plant {}: no such model file (or use --plant twin)", f.plant));
  return ResolvePlantSpec(f.plant);
}

SimSetup SetupFromFlags(const std::string& command, const MissionFlags& f, bool single_mission) {
  if (single_mission && MissionIsSet(f))
    throw InputError(fmt::format(
        "--mission {}: a mission set; ugv {} runs one mission (sets run in simulate, compare, "
        "montecarlo)",
        f.mission, command));
  SimSetup s;
  s.missions = single_mission ? std::vector<Mission>{ResolveMission(f.mission)}
                              : ResolveMissionSet(f.mission);
  s.mission_set = !single_mission && MissionIsSet(f);
  NavigationFromFlags(f, s.missions);
  const std::optional<GncSettings> settings = SettingsFromFlags(f);  // read once
  for (Mission& m : s.missions) {
    if (settings) m = ApplyGncSettings(std::move(m), *settings, "--settings " + f.settings);
    PrintWarnings(command, m);
  }
  s.controllers = ControllersFromFlags(f, settings);
  s.options.controller = s.controllers.front();
  s.options.plant = PlantFromFlags(f);
  s.options.seed = f.seed;
  return s;
}

}  // namespace ugv::cli
