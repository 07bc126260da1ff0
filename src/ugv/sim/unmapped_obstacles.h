#pragma once
// Seeded fields with obstacles on no map (docs/navigation.md, "Obstacles the map lacks"),
// the set "unmapped[:COUNT[:SEED]]".
//
// Field i of seed S is random-obstacles field i of S (random_obstacles.h: its circles are
// the map the robot plans on) with `count` unmapped circles added, drawn from
// Rng(MixSeed(S ^ kUnmappedSalt, i)) so that they obstruct the robot's first path:
//   position  the point of the first plan (on the mapped circles only) at a uniform
//             fraction in [0.2, 0.85] of its length, moved by a uniform offset in
//             [-lateral_m, lateral_m] along each axis;
//   radius    uniform in [min_radius_m, max_radius_m];
//   refused   when its surface is closer than start_margin_m to the start, closer than
//             apf.rho0_m + 0.1 m to the goal, or closer than spacing_m to another circle.
// The set of `count` is then kept only if a path exists with every circle known: the grid
// planner finds one on the costmap of all of them whose clearance (the costmap's distance
// along it) is at least collision_radius_m + path_margin_m; else all are drawn again (at
// most kMaxUnmappedDraws times, then the field has none). The timeout is the field's plus
// 15 s per unmapped circle. The scanner runs (ScannerActive).

#include <cstdint>
#include <vector>

#include "ugv/sim/mission.h"

namespace ugv {

struct UnmappedFieldParams {
  int count = 3;                ///< unmapped circles per field, >= 0
  double min_radius_m = 0.1;    ///< >= 0
  double max_radius_m = 0.3;    ///< >= min_radius_m
  double lateral_m = 0.15;      ///< offset from the first path per axis
  double start_margin_m = 1.0;  ///< surface to the start
  double spacing_m = 0.5;       ///< surface to any other circle's surface
  double path_margin_m = 0.15;  ///< clearance of the full-knowledge path beyond the radius
};

inline constexpr std::uint64_t kUnmappedSalt = 0x756e6d6170706564ULL;  // "unmapped"
inline constexpr int kMaxUnmappedDraws = 200;

/// Field i of `seed`, named "unmapped-<seed>-<i>".
Mission UnmappedField(std::uint64_t seed, int index, const UnmappedFieldParams& p = {});
/// Fields 0 .. count-1; throws InputError for count outside [1, kMaxRandomMissions].
std::vector<Mission> UnmappedMissions(int count, std::uint64_t seed,
                                      const UnmappedFieldParams& p = {});

}  // namespace ugv
