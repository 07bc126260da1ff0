#include "ugv/navigation/obstacle_layer.h"

#include <algorithm>
#include <cmath>

namespace ugv {

ObstacleLayer::ObstacleLayer(const OccupancyGrid& planning)
    : grid_(planning), marks_(planning.cells.size(), 0) {}

std::vector<GridIndex> ObstacleLayer::Update(const Pose2& sensor, const LaserScan& scan,
                                             const ObstacleLayerParams& p) {
  const double res = grid_.resolution_m;
  // The rays in the grid's frame, in cells: origin o, direction (cos, sin)(heading + a_i).
  const Vec2 o =
      (1.0 / res) * grid_.origin.WorldToBody(sensor.Position() - grid_.origin.Position());
  const double heading = sensor.psi_rad - grid_.origin.psi_rad;
  const auto cell_at = [&](double t, double a) {
    return GridIndex{static_cast<int>(std::floor(o.x + t * std::cos(a))),
                     static_cast<int>(std::floor(o.y + t * std::sin(a)))};
  };
  // Clearing first, then marking (as Nav2: a beam does not clear another's return).
  std::vector<GridIndex> cleared;
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double r = scan.ranges_m[i];
    if (std::isnan(r)) continue;  // a dropout says nothing
    const double a = heading + scan.AngleOf(i);
    const bool hit = std::isfinite(r);
    const double reach = (hit ? r : std::min(scan.range_max_m, p.clear_range_m)) / res;
    const GridIndex end = cell_at(reach, a);
    const double ux = std::cos(a), uy = std::sin(a);
    for (double t = 0.0; t < reach; t += 0.5) {
      const GridIndex c{static_cast<int>(std::floor(o.x + t * ux)),
                        static_cast<int>(std::floor(o.y + t * uy))};
      if (!grid_.Contains(c) || (hit && c == end)) continue;
      std::uint8_t& m = marks_[grid_.Index(c)];
      if (m == 0) continue;
      m = 0;
      --marked_;
      cleared.push_back(c);
    }
  }
  std::vector<GridIndex> fresh;
  for (std::size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r > p.mark_range_m) continue;
    const GridIndex c = cell_at(r / res, heading + scan.AngleOf(i));
    if (!grid_.Contains(c)) continue;
    const std::size_t k = grid_.Index(c);
    if (marks_[k] != 0 || grid_.cells[k] == CellState::kOccupied) continue;
    marks_[k] = 1;
    ++marked_;
    if (std::find(cleared.begin(), cleared.end(), c) == cleared.end()) fresh.push_back(c);
  }
  return fresh;
}

OccupancyGrid ObstacleLayer::Overlay() const {
  OccupancyGrid g = grid_;
  for (std::size_t k = 0; k < marks_.size(); ++k)
    if (marks_[k] != 0) g.cells[k] = CellState::kOccupied;
  return g;
}

}  // namespace ugv
