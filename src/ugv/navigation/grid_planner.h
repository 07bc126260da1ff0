#pragma once
// The global planner (docs/navigation.md, "Maps and the global planner"): A* over an
// inflated costmap with 8-connectivity, as Nav2's NavFn / Smac 2D, then smoothing.
//
// Search. A cell is traversable when its cost is below kCostInscribed (unknown cells
// when allow_unknown, at kCostUnknown's weight); a diagonal step needs both cells beside
// it traversable (no corner cutting). The cost of a step of length l [cells] into a cell
// of cost c is
//   l (1 + cost_weight c / 252)
// and the heuristic is the octile distance (admissible: every step costs at least l).
// The start and goal cells are accepted when their cost is below kCostLethal (a robot may
// start or stop within the inscribed band of an obstacle that the validation allows).
//
// Smoothing, in two passes that never reduce the clearance below what the search gave:
//   1. line-of-sight shortcuts: from each kept point, the later points in turn while a
//      straight line to them keeps a clearance (the costmap's distance d, sampled every
//      half cell) of at least min(keep_clearance_m, the least d of the path between);
//      the last such point is kept next (greedy, linear in the path's visible length);
//   2. the polyline resampled every `sample_spacing_m` and relaxed `smoothing_passes`
//      times, p_i += w (p_{i-1} + p_{i+1} - 2 p_i), a move kept only when the clearance
//      of the two segments at p_i does not drop below min(keep_clearance_m, theirs before).
// The path starts at the exact start and ends at the exact goal.

#include <string>
#include <vector>

#include "ugv/navigation/occupancy_grid.h"

namespace ugv {

struct GridPlannerParams {
  double cost_weight = 3.0;        ///< weight of the inflated cost, >= 0
  bool allow_unknown = true;       ///< unknown cells traversable (Nav2's default)
  bool smooth = true;              ///< shortcuts and relaxation (false: the cell centres)
  double keep_clearance_m = 0.5;   ///< clearance that smoothing may not cut below [m]
  double sample_spacing_m = 0.1;   ///< of the smoothed path [m], > 0
  int smoothing_passes = 10;       ///< >= 0
  double smoothing_weight = 0.25;  ///< w in (0, 0.5]
  bool operator==(const GridPlannerParams&) const = default;
};

enum class PlanStatus { kFound, kStartOutside, kGoalOutside, kStartBlocked, kGoalBlocked, kNoPath };

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::vector<Vec2> path;        ///< world points, start first, goal last (when found)
  double length_m = 0.0;         ///< of `path`
  int expanded = 0;              ///< cells taken off the open list
  double min_clearance_m = 0.0;  ///< least d along the path (sampled every half cell)
  bool found() const { return status == PlanStatus::kFound; }
};

/// A line saying why a plan failed, e.g. "no path from (0, 0) to (6, 3): every route is
/// blocked on the grid inflated by the robot's radius", "" when found.
std::string PlanFailureText(const PlanResult& r, Vec2 start, Vec2 goal);

PlanResult PlanOnGrid(const Costmap& map, Vec2 start, Vec2 goal, const GridPlannerParams& p = {});

/// The least distance d of the costmap along a polyline, sampled every half cell.
double PathClearance(const Costmap& map, const std::vector<Vec2>& path);
/// Length of a polyline [m].
double PathLength(const std::vector<Vec2>& path);

}  // namespace ugv
