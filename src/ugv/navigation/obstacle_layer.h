#pragma once
// The obstacle layer of the costmap (docs/navigation.md, "Obstacles the map lacks"), as
// Nav2's ObstacleLayer: a 2-D range scan marks and clears cells of a grid laid over the
// planning grid.
//
// A scan (as sensor_msgs/LaserScan) has beam i at angle a_i = angle_min + i angle_increment
// in the sensor frame (the robot's: x forward, counter-clockwise), a range r_i per beam:
//   finite in [range_min, range_max]   a return: the surface is at r_i
//   +inf                                no return within range_max: the beam's way is free
//   NaN                                 a dropout: the beam says nothing
// From the sensor pose (x, y, psi), the point of beam i is (x, y) + r_i (cos, sin)(psi + a_i).
//   marking   the cell holding the point of a return with r_i <= mark_range_m, unless the
//             cell is occupied in the planning grid already (the map knows it);
//   clearing  every marked cell the beam passes before its return (or up to
//             min(range_max, clear_range_m) without one), sampled every half cell, except
//             the return's own cell.
// Everything is deterministic; no allocation once the layer exists, except the list of
// newly marked cells.

#include <cstdint>
#include <vector>

#include "ugv/core/pose.h"
#include "ugv/navigation/occupancy_grid.h"

namespace ugv {

/// A planar range scan in the sensor frame (see the header comment).
struct LaserScan {
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  std::vector<double> ranges_m;
  double AngleOf(std::size_t i) const {
    return angle_min_rad + static_cast<double>(i) * angle_increment_rad;
  }
};

struct ObstacleLayerParams {
  double mark_range_m = 3.5;   ///< returns farther than this do not mark, > 0
  double clear_range_m = 4.0;  ///< beams clear at most this far, > 0
  bool operator==(const ObstacleLayerParams&) const = default;
};

class ObstacleLayer {
 public:
  /// A layer over `planning`'s cells (its geometry; its occupied cells are not marked).
  explicit ObstacleLayer(const OccupancyGrid& planning);
  /// Marks and clears with one scan from `sensor`; the cells it newly marked.
  std::vector<GridIndex> Update(const Pose2& sensor, const LaserScan& scan,
                                const ObstacleLayerParams& p);
  bool Marked(GridIndex c) const { return marks_[grid_.Index(c)] != 0; }
  int marked() const { return marked_; }
  /// The planning grid with the marked cells occupied.
  OccupancyGrid Overlay() const;

 private:
  OccupancyGrid grid_;  ///< the planning grid
  std::vector<std::uint8_t> marks_;
  int marked_ = 0;
};

}  // namespace ugv
