#pragma once
// Missions (docs/simulation.md): start pose, goal, obstacles, end conditions, APF and
// stuck-detection parameters, and optional per-controller settings. Read from
// YAML (config/missions/*.yaml documents every key) or one of the thesis's
// built-in missions.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ugv/control/controller.h"
#include "ugv/core/pose.h"
#include "ugv/guidance/apf.h"
#include "ugv/sim/mission_navigation.h"
#include "ugv/sim/range_sensor.h"

namespace ugv {

struct Mission {
  std::string name;
  Pose2 start;
  Vec2 goal_m;
  std::vector<Obstacle> obstacles;
  /// Obstacles on no map (`unmapped_obstacles:`): physical (collisions, clearance) but unknown
  /// to the APF and the planner; only the range sensor sees them (docs/navigation.md).
  std::vector<Obstacle> unmapped_obstacles;
  /// The simulated range scanner (`scanner:`); it runs when enabled or when the mission has
  /// unmapped obstacles (ScannerActive).
  RangeSensorParams scanner;
  double goal_tolerance_m = 0.1;  ///< goal reached when ||(x, y) - goal|| <= this
  double timeout_s = 60.0;        ///< > 0
  double sample_time_s = 0.1;     ///< Ts of guidance and control, > 0
  double collision_radius_m =
      0.16;  ///< robot half-diagonal: closer to an obstacle surface is a collision
  ApfParams apf;
  StuckParams stuck;
  /// Settings by controller name (e.g. "pid" -> {"speed_kp": 0.8}), applied over the defaults.
  std::map<std::string, ControllerSettings> controller_settings;
  /// The global planner, the progress checker and the recoveries (sim/mission_navigation.h).
  NavigationParams navigation;
  /// A map file's cells (`map:`), obstacles for planning and for collisions; null without.
  std::shared_ptr<const MapLayer> map;
  /// The costmap and plan shared by every run (PrepareNavigation); null without a planner.
  std::shared_ptr<const NavigationWorld> world;
};

/// Resource bounds of a mission (a file that exceeds them is refused, naming the bound).
inline constexpr std::size_t kMaxMissionObstacles = 10000;
inline constexpr double kMaxMissionSteps = 2e6;  ///< timeout_s / sample_time_s

/// Throws InputError naming the first bad field; `where` names the source. Besides
/// the ranges of the fields, refuses missions that cannot succeed: the start in
/// collision, no point within the goal tolerance free of an obstacle, or a goal
/// farther than V_max x timeout_s (the fastest straight run would time out).
void ValidateMission(const Mission& m, const std::string& where);

/// What makes a valid mission likely to fail, in words (e.g. the goal within an
/// obstacle's APF influence distance, where the repulsion opposes the attraction).
std::vector<std::string> MissionWarnings(const Mission& m);

/// Distance from p to the nearest obstacle surface [m] (+inf without obstacles), the
/// map's occupied cells and (unless `unmapped` is false) the unmapped obstacles included;
/// `index` (optional) receives i < n for obstacles[i], n + j for unmapped_obstacles[j],
/// n + u for the map (n, u: the numbers of obstacles and unmapped obstacles).
double ObstacleClearance(const Mission& m, Vec2 p, std::size_t* index = nullptr,
                         bool unmapped = true);
/// "obstacles[i]", "unmapped_obstacles[j]" or "the map" for an index of ObstacleClearance.
std::string ObstacleLabel(const Mission& m, std::size_t index);
/// The scanner runs: m.scanner.enabled, or the mission has unmapped obstacles.
bool ScannerActive(const Mission& m);

/// The thesis's missions: "obstacle-free", "obstacles", "real" (docs/simulation.md).
std::vector<std::string> BuiltinMissionNames();
/// Throws InputError for an unknown name.
Mission BuiltinMission(const std::string& name);
/// Loads a mission file (strict: unknown keys are errors with file and line).
Mission LoadMission(const std::string& path);
/// A built-in name, or else a file path.
Mission ResolveMission(const std::string& name_or_path);
/// `controller` as the mission runs it: its defaults at the mission's sample time with
/// the mission's `controllers: <name>` settings over them, checked (ResolveController;
/// errors prefixed with `where`).
ControllerConfig MissionController(const Mission& m, const std::string& controller,
                                   const std::string& where = "");
/// YAML text of a mission, loadable by LoadMission (deterministic).
std::string MissionToYaml(const Mission& m);

}  // namespace ugv
