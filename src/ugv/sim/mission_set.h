#pragma once
// Mission sets (docs/simulation.md, "Mission sets"): named families of
// missions beyond the thesis's three, run by simulate, compare and montecarlo
// mission by mission with a total.
//
// A spec is one of
//   NAME                   a built-in mission (BuiltinMissionNames()) -> one mission
//   FILE.yaml              a mission file -> one mission
//   SET[:ARG[:ARG...]]     a registered set (MissionSets()), e.g.
//                          any-heading                 16 obstacle-free missions
//                          random-obstacles:COUNT:SEED COUNT seeded obstacle fields
//                          unmapped:COUNT:SEED         the same with 3 unmapped obstacles each
//                          u-trap, maze, corridor      one mission each, with the planner
//   SPEC,SPEC,...          the missions of each in turn
// An existing file wins over a set of the same name.

#include <functional>
#include <string>
#include <vector>

#include "ugv/sim/mission.h"

namespace ugv {

/// One registered set.
struct MissionSetEntry {
  std::string name;     ///< the spec's head, e.g. "random-obstacles"
  std::string syntax;   ///< e.g. "random-obstacles[:COUNT[:SEED]]"
  std::string summary;  ///< one line for help texts
  /// The missions for the arguments after the name (split at ':'); throws
  /// InputError for bad arguments.
  std::function<std::vector<Mission>(const std::vector<std::string>& args)> make;
};

/// The registered sets, in the order help texts list them.
std::vector<MissionSetEntry> MissionSets();
/// True when `spec` names a registered set (whatever its arguments).
bool IsMissionSet(const std::string& spec);
/// The missions of a spec (see the header comment): one for a built-in name or a
/// file, several for a set. Throws InputError naming the spec for anything else.
std::vector<Mission> ResolveMissionSet(const std::string& spec);

/// The "any-heading" set: start (0, 0, psi0) with psi0 in {0, pi/2, pi, -pi/2} x
/// goals (1.6, 0.9), (-0.85, 0.85), (-0.85, -1.8), (0.95, -1.15): one per quadrant,
/// 1.84, 1.20, 1.99 and 1.49 m away at bearings 29, 135, -115 and -50 deg, chosen so
/// that the 16 missions have 16 different bearings of the goal relative to the start
/// heading (every 15-25 deg around the circle, up to 155 deg behind); no
/// obstacles, 60 s each.
std::vector<Mission> AnyHeadingMissions();

/// The "u-trap" set: start (0, 0, 0), goal (6, 0) (docs/navigation.md): a U of 15 obstacles of
/// radius 0.25 m, 0.4 m apart (no gap), its bottom on x = 3.5 from y = -1.2 to 1.2 and its arms
/// along y = +-1.2 from x = 2 to 3.5, opening towards the start: the APF alone walks into it and
/// stops. planner: grid, 150 s.
std::vector<Mission> UTrapMissions();
/// The "maze" set: the map data/maps/maze.yaml (scripts/make-maze-map.py), start
/// (0, 0, pi/2), goal (6, 0), planner: grid, 300 s.
std::vector<Mission> MazeMissions();
/// The bundled maze map (data/maps/maze.yaml in the source tree).
std::string MazeMapPath();
/// The "corridor" set: the map data/maps/corridor.yaml (scripts/make-corridor-map.py: an
/// L-shaped corridor 1.2 m wide, 10.2 m along x then 7.2 m along y), start (0, 0, 0), goal
/// (9, 6), six obstacles of radius 0.12 m in it, 0.3 m either side of its centre line
/// (three in each leg); the planner by default (a map), 240 s.
std::vector<Mission> CorridorMissions();
std::string CorridorMapPath();

}  // namespace ugv
