#pragma once
// Seeded random obstacle fields (docs/simulation.md, "Mission sets"), the set
// "random-obstacles[:COUNT[:SEED]]".
//
// Mission i of seed S is drawn from Rng(MixSeed(S, i)), so a field depends on
// (S, i) only. Each field:
//   start  (0, 0, psi0),  psi0 uniform in [-pi, pi)
//   goal   at a distance uniform in [min_distance_m, max_distance_m], direction uniform
//   free path  the polyline start -> w -> goal, w = the start-goal midpoint shifted
//          sideways by a uniform fraction in [-waypoint_offset, waypoint_offset] of
//          the distance
//   obstacles  a count uniform in [min_obstacles, max_obstacles], each at a uniform
//          along-track position in [0.1, 0.9] of the distance and a uniform lateral
//          offset in [-lateral_spread_m, lateral_spread_m] of the start-goal line,
//          radius uniform in [0, max_radius_m]; a draw is rejected (and redrawn, up to
//          kMaxDrawsPerObstacle times) when its surface is closer than
//          free_path_clearance_m to the free path, or closer than
//          apf.rho0_m + goal_margin_m to the goal (so the goal is not within any
//          obstacle's APF influence)
//   timeout  20 s + 15 s per metre of the free path.
// The guarantee: every point of the free path is at least free_path_clearance_m
// (> collision_radius_m) from every obstacle surface, so a collision-free path
// from start to goal exists; ValidateMission accepts every field (checked on
// generation).

#include <array>
#include <cstdint>
#include <vector>

#include "ugv/sim/mission.h"

namespace ugv {

struct RandomFieldParams {
  int min_obstacles = 1;                ///< >= 0
  int max_obstacles = 8;                ///< >= min_obstacles
  double min_distance_m = 3.0;          ///< start-goal distance, > 0
  double max_distance_m = 7.0;          ///< >= min_distance_m
  double max_radius_m = 0.35;           ///< obstacle radius bound, >= 0
  double lateral_spread_m = 1.5;        ///< > 0
  double waypoint_offset = 0.3;         ///< of the distance, >= 0
  double free_path_clearance_m = 0.45;  ///< > the mission's collision_radius_m
  double goal_margin_m = 0.1;           ///< beyond apf.rho0_m, >= 0
};

inline constexpr int kMaxDrawsPerObstacle = 100;
inline constexpr int kMaxRandomMissions = 100000;

struct RandomField {
  Mission mission;
  std::array<Vec2, 3> free_path;  ///< start, waypoint, goal
};

/// Field i of `seed`, named "random-obstacles-<seed>-<i>".
RandomField RandomObstacleField(std::uint64_t seed, int index, const RandomFieldParams& p = {});
/// Fields 0 .. count-1 of `seed`; throws InputError for count outside [1, kMaxRandomMissions].
std::vector<Mission> RandomObstacleMissions(int count, std::uint64_t seed,
                                            const RandomFieldParams& p = {});

/// Distance from q to the polyline a-b-c [m].
double DistanceToPath(const std::array<Vec2, 3>& path, Vec2 q);

}  // namespace ugv
