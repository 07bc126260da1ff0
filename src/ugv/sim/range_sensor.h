#pragma once
// The simulated 2-D range scanner (docs/navigation.md, "Obstacles the map lacks"): `beams`
// beams evenly over the field of view, centred on the robot's heading, from the true pose
// at the robot's centre. Beam i, at a_i = -fov/2 + (i + 1/2) fov / beams, returns the
// distance to the first surface it meets:
//   circles   the mission's obstacles, mapped and unmapped, exactly (a point obstacle as a
//             post of radius kPostRadiusM); only circles within range_max_m + radius of the
//             robot, and only the beams within the angle each subtends, are intersected;
//   the map   sphere tracing on the map's distance field: from t = 0, t += max(d(t) -
//             res/sqrt(2), res/2) until d(t) = 0 (an occupied cell: the return) or
//             t > range_max_m; the return is then within about a cell of the wall.
// Then, per beam and from the sensor's own seeded stream: with probability dropout a NaN
// (no reading); else r + N(0, noise_m^2), and +inf when that is outside [range_min_m,
// range_max_m] (no return).

#include <cstdint>
#include <vector>

#include "ugv/core/pose.h"
#include "ugv/core/rng.h"
#include "ugv/guidance/apf.h"
#include "ugv/navigation/obstacle_layer.h"

namespace ugv {

struct MapLayer;

inline constexpr double kPostRadiusM = 0.02;

struct RangeSensorParams {
  bool enabled = false;                ///< scans every sample even without unmapped obstacles
  int beams = 360;                     ///< in [1, 4096]
  double fov_rad = 6.283185307179586;  ///< in (0, 2 pi]
  double range_min_m = 0.05;           ///< >= 0
  double range_max_m = 4.0;            ///< > range_min_m
  double noise_m = 0.01;               ///< 1-sigma range noise, >= 0
  double dropout = 0.01;               ///< probability of no reading per beam, in [0, 1)
  ObstacleLayerParams layer;           ///< how the navigator marks and clears with the scans
  /// A path closer than this to a newly marked cell (its centre) is blocked: replan [m], > 0.
  double replan_clearance_m = 0.3;
  /// The least time between two plans for a cell within replan_clearance_m [s], >= 0 (one
  /// within the collision radius replans at once).
  double replan_period_s = 1.0;
  bool operator==(const RangeSensorParams&) const = default;
};

/// Throws InputError "<where>: scanner: <key> = <value> must be ..." for a bad setting.
void ValidateRangeSensorParams(const RangeSensorParams& p, const std::string& where);

class RangeSensor {
 public:
  RangeSensor(const RangeSensorParams& p, std::uint64_t seed);
  void Reset();
  /// One scan from `truth` of `circles` and (when not null) the map's occupied cells.
  const LaserScan& Scan(const Pose2& truth, const std::vector<Obstacle>& circles,
                        const MapLayer* map);
  const LaserScan& last() const { return scan_; }

 private:
  RangeSensorParams p_;
  std::uint64_t seed_;
  Rng rng_;
  LaserScan scan_;
};

/// The exact range along direction u (unit) from o to the circle (c, r): +inf without a hit.
double RayCircle(Vec2 o, Vec2 u, Vec2 c, double r);

}  // namespace ugv
