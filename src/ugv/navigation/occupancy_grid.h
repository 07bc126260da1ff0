#pragma once
// Occupancy grids for global planning (docs/navigation.md, "Maps and the global planner").
//
// A grid is ROS's nav_msgs/OccupancyGrid in spirit: width x height square cells of
// `resolution_m`, cell (0, 0) the one whose lower-left corner is at `origin` (the map's
// pose; yaw turns the grid about that corner), rows growing along the grid's y axis.
// Each cell is free, occupied or unknown.
//
// Inflation (as Nav2's inflation layer): d = the distance from a cell's centre to the
// surface of the nearest occupied cell (an exact Euclidean distance transform of the
// occupied cells, minus half a cell), and the cost
//   254 (lethal)                                         occupied
//   253 (inscribed)                                      d <= r_i
//   252 exp(-k (d - r_i))                                r_i < d <= r_infl
//   0                                                    d > r_infl
// with r_i the robot's inscribed radius, r_infl = r_i + the margin and k the cost scaling
// factor [1/m]. Unknown cells cost kCostUnknown (255) before inflation looks at them.
//
// Everything is a value type; the functions are pure.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ugv/core/pose.h"
#include "ugv/guidance/apf.h"

namespace ugv {

enum class CellState : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

inline constexpr std::uint8_t kCostFree = 0;
inline constexpr std::uint8_t kCostMaxInflated = 252;
inline constexpr std::uint8_t kCostInscribed = 253;
inline constexpr std::uint8_t kCostLethal = 254;
inline constexpr std::uint8_t kCostUnknown = 255;

struct GridIndex {
  int x = 0;
  int y = 0;
  friend bool operator==(GridIndex a, GridIndex b) { return a.x == b.x && a.y == b.y; }
};

struct OccupancyGrid {
  double resolution_m = 0.05;    ///< cell edge [m], > 0
  Pose2 origin;                  ///< pose of cell (0, 0)'s lower-left corner in the world
  int width = 0;                 ///< cells along the grid's x axis
  int height = 0;                ///< cells along the grid's y axis
  std::vector<CellState> cells;  ///< row-major, index y * width + x

  bool Contains(GridIndex c) const { return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height; }
  std::size_t Index(GridIndex c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(c.x);
  }
  CellState At(GridIndex c) const { return cells[Index(c)]; }
  /// The cell holding world point p (it may lie outside the grid: check Contains).
  GridIndex CellOf(Vec2 p) const;
  /// The world position of a cell's centre.
  Vec2 CentreOf(GridIndex c) const;
};

/// A grid of `width` x `height` cells, all in `state`.
OccupancyGrid MakeGrid(double resolution_m, const Pose2& origin, int width, int height,
                       CellState state = CellState::kFree);

/// Marks occupied every cell that a circle touches (a point obstacle: its cell). Cells
/// outside the grid are ignored.
void RasteriseCircles(OccupancyGrid& grid, std::span<const Obstacle> circles);

struct InflationParams {
  double inscribed_radius_m = 0.16;  ///< r_i, the robot's radius [m], >= 0
  double inflation_margin_m = 0.35;  ///< r_infl - r_i [m], >= 0
  double cost_scaling_factor = 5.0;  ///< k [1/m], >= 0
};

/// The inflated grid: the source grid, the distance d of each cell and its cost.
struct Costmap {
  OccupancyGrid grid;
  InflationParams params;
  std::vector<float> distance_m;   ///< d per cell (0 on occupied cells, +inf without any)
  std::vector<std::uint8_t> cost;  ///< per cell, the table in the header comment

  std::uint8_t CostAt(GridIndex c) const { return cost[grid.Index(c)]; }
  /// d at the cell holding p; +inf outside the grid.
  double DistanceAt(Vec2 p) const;
};

Costmap Inflate(OccupancyGrid grid, const InflationParams& p);

/// Squared Euclidean distance transform (Felzenszwalb and Huttenlocher 2012) of the
/// cells for which `seed` is true, in cells^2 between cell centres.
std::vector<float> SquaredDistanceTransform(int width, int height, const std::vector<bool>& seed);

}  // namespace ugv
