#pragma once
// A mission's global navigation (docs/navigation.md): its map, the planner and its
// settings, the progress checker and the recovery behaviours, and the world built from
// them once per mission (the inflated costmap and the plan from the start), which every
// run of the mission shares.
//
// The planner runs whenever a mission has obstacles (mapped or not) or a map and no
// `planner:` key, or
// with `planner: grid` (A*, navigation/grid_planner.h). `planner: none` is the thesis's APF
// alone, bit for bit, as is a mission with neither obstacles nor a map.
//
// The planning grid: the map's cells when the mission has a map, else a grid over the
// start, the goal and the obstacles with `grid_margin_m` around them; the mission's
// circles rasterised into it; inflated by collision_radius_m + inflation_margin_m.
// Collisions: with the circles exactly, as without a planner; with a map's occupied
// cells, the true centre closer than collision_radius_m to an occupied cell's surface
// (the distance transform of the map's cells, at the cell holding the centre).

#include <array>
#include <memory>
#include <string>

#include "ugv/navigation/grid_planner.h"
#include "ugv/navigation/occupancy_grid.h"

namespace ugv {

struct Mission;
class YamlMap;

/// Nav2's SimpleProgressChecker: stuck when the robot has not moved
/// required_movement_radius_m from where it last did within movement_time_allowance_s.
struct ProgressCheckerParams {
  double required_movement_radius_m = 0.5;  ///< > 0
  double movement_time_allowance_s = 10.0;  ///< > 0
  bool operator==(const ProgressCheckerParams&) const = default;
};

enum class RecoveryKind { kNone = 0, kReplan = 1, kSpin = 2, kBackUp = 3, kWait = 4 };
inline constexpr int kRecoveryKinds = 4;  ///< kReplan .. kWait
/// "none", "replan", "spin", "back-up", "wait".
const char* RecoveryName(RecoveryKind k);

/// The recovery sequence, run in the order replan, spin, back up, wait (then again),
/// each at most max_each times; after every behaviour the path is planned again from
/// where the robot is.
struct RecoveryParams {
  int max_each = 2;                ///< N, >= 0
  double spin_angle_rad = 1.57;    ///< turned in place, towards the path, > 0
  double spin_pwm_us = 9000.0;     ///< per track, opposite signs, in (0, 20000]
  double spin_timeout_s = 8.0;     ///< > 0
  double backup_distance_m = 0.3;  ///< > 0; skipped when the way back is not clear
  double backup_pwm_us = 7000.0;   ///< in (0, 20000]
  double backup_timeout_s = 5.0;   ///< > 0
  double wait_s = 3.0;             ///< > 0
  bool operator==(const RecoveryParams&) const = default;
};

struct NavigationParams {
  std::string planner;  ///< "grid", "none", or "" (grid with obstacles or a map, else none)
  std::string map;      ///< the map file as given ("" without)
  /// The pose navigated on: "odometry", "ekf", or "" (the EKF when the planner runs, else
  /// odometry: sim/navigation_estimate.h).
  std::string estimate;
  double resolution_m = 0.05;        ///< of a grid rasterised from the circles, > 0
  double grid_margin_m = 2.0;        ///< around start, goal and obstacles, >= 0
  double inflation_margin_m = 0.35;  ///< inflation radius beyond collision_radius_m, >= 0
  double cost_scaling_factor = 5.0;  ///< [1/m], >= 0
  double lookahead_m = 0.6;          ///< carrot distance along the path, > 0
  GridPlannerParams grid;
  ProgressCheckerParams progress;
  RecoveryParams recovery;
  bool operator==(const NavigationParams&) const = default;
};

/// The names `planner:` and the command line accept.
std::vector<std::string> PlannerNames();
/// Throws InputError "<where>: <field> = <value> ..." for the first bad setting.
void ValidateNavigationParams(const NavigationParams& p, const std::string& where);

/// The `navigation:` mapping of a mission file (unknown keys are errors with the line).
NavigationParams ReadNavigationParams(const YamlMap& y, NavigationParams p);
/// YAML of the settings that differ from the defaults, "" when none do (for MissionToYaml).
std::string NavigationToYaml(const NavigationParams& p);

/// A loaded map file: its grid and distance field (Costmap::distance_m), for planning and
/// for collisions.
struct MapLayer {
  std::string path;
  Costmap distance;  ///< the map's grid inflated by nothing: distance_m is the clearance
};
std::shared_ptr<const MapLayer> LoadMapLayer(const std::string& yaml_path);

/// What every run of a mission shares: the costmap and the plan from the start.
struct NavigationWorld {
  Costmap costmap;
  PlanResult initial;
  double build_s = 0.0;  ///< wall time to build the costmap and plan [s]
  // What it was built from (NavigationWorldMatches).
  std::vector<Obstacle> obstacles;
  std::vector<Obstacle> unmapped;  ///< not in the costmap: they only widen its bounds
  Pose2 start;
  Vec2 goal;
  double collision_radius_m = 0.0;
  NavigationParams params;
  const MapLayer* map = nullptr;
};

/// The planner runs for this mission (see the header comment).
bool PlannerEnabled(const Mission& m);
/// The costmap of the mission (see the header comment) and the plan from its start.
std::shared_ptr<const NavigationWorld> BuildNavigationWorld(const Mission& m);
bool NavigationWorldMatches(const NavigationWorld& w, const Mission& m);
/// Builds m.world when the planner runs and it is missing or stale (else clears it).
void PrepareNavigation(Mission& m);

}  // namespace ugv
