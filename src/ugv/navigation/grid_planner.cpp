#include "ugv/navigation/grid_planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace ugv {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

struct OpenEntry {
  double f;
  std::uint32_t index;
  // std::priority_queue is a max-heap: the smallest f (then the smallest index) on top.
  friend bool operator<(const OpenEntry& a, const OpenEntry& b) {
    return a.f != b.f ? a.f > b.f : a.index > b.index;
  }
};

bool Traversable(std::uint8_t c, const GridPlannerParams& p) {
  if (c == kCostUnknown) return p.allow_unknown;
  return c < kCostInscribed;
}

double Octile(GridIndex a, GridIndex b) {
  const double dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  return std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy);
}

// A* from s to g; the cells of the path, goal last (empty when there is none).
std::vector<GridIndex> Search(const Costmap& m, GridIndex s, GridIndex g,
                              const GridPlannerParams& p, int* expanded) {
  const OccupancyGrid& grid = m.grid;
  const std::size_t n = grid.cells.size();
  std::vector<double> cost_so_far(n, std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> parent(n, -1);
  std::vector<bool> closed(n, false);
  std::priority_queue<OpenEntry> open;
  const auto start = static_cast<std::uint32_t>(grid.Index(s));
  const auto goal = static_cast<std::uint32_t>(grid.Index(g));
  cost_so_far[start] = 0.0;
  open.push({Octile(s, g), start});
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const auto ok = [&](GridIndex c) {
    if (!grid.Contains(c)) return false;
    const std::size_t i = grid.Index(c);
    return i == goal || Traversable(m.cost[i], p);
  };
  while (!open.empty()) {
    const OpenEntry e = open.top();
    open.pop();
    if (closed[e.index]) continue;
    closed[e.index] = true;
    ++*expanded;
    if (e.index == goal) break;
    const GridIndex c{static_cast<int>(e.index % grid.width),
                      static_cast<int>(e.index / grid.width)};
    for (int k = 0; k < 8; ++k) {
      const GridIndex nb{c.x + kDx[k], c.y + kDy[k]};
      if (!ok(nb)) continue;
      if (k >= 4 && (!ok({c.x + kDx[k], c.y}) || !ok({c.x, c.y + kDy[k]}))) continue;
      const std::size_t ni = grid.Index(nb);
      if (closed[ni]) continue;
      const double cell_cost = std::min<double>(m.cost[ni], kCostMaxInflated);
      const double step = (k >= 4 ? kSqrt2 : 1.0) * (1.0 + p.cost_weight * cell_cost / 252.0);
      const double tentative = cost_so_far[e.index] + step;
      if (tentative < cost_so_far[ni]) {
        cost_so_far[ni] = tentative;
        parent[ni] = static_cast<std::int32_t>(e.index);
        open.push({tentative + Octile(nb, g), static_cast<std::uint32_t>(ni)});
      }
    }
  }
  std::vector<GridIndex> cells;
  if (!closed[goal]) return cells;
  for (std::int32_t i = static_cast<std::int32_t>(goal); i >= 0; i = parent[i])
    cells.push_back({i % grid.width, i / grid.width});
  std::reverse(cells.begin(), cells.end());
  return cells;
}

// The least d on the segment a-b, sampled every half cell (both ends included).
double SegmentClearance(const Costmap& m, Vec2 a, Vec2 b) {
  const double len = (b - a).Norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.5 * m.grid.resolution_m))));
  double least = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= steps; ++i)
    least = std::min(least, m.DistanceAt(a + (static_cast<double>(i) / steps) * (b - a)));
  return least;
}

std::vector<Vec2> Shortcut(const Costmap& m, const std::vector<Vec2>& pts, double keep_m) {
  std::vector<Vec2> out{pts.front()};
  std::size_t i = 0;
  while (i + 1 < pts.size()) {
    std::size_t best = i + 1;
    double path_least = std::min(m.DistanceAt(pts[i]), m.DistanceAt(pts[i + 1]));
    for (std::size_t j = i + 2; j < pts.size(); ++j) {
      path_least = std::min(path_least, m.DistanceAt(pts[j]));
      if (SegmentClearance(m, pts[i], pts[j]) < std::min(keep_m, path_least)) break;
      best = j;
    }
    out.push_back(pts[best]);
    i = best;
  }
  return out;
}

std::vector<Vec2> Resample(const std::vector<Vec2>& pts, double spacing_m) {
  std::vector<Vec2> out{pts.front()};
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const Vec2 a = pts[i - 1], b = pts[i];
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).Norm() / spacing_m)));
    for (int k = 1; k <= steps; ++k) out.push_back(a + (static_cast<double>(k) / steps) * (b - a));
  }
  return out;
}

void Relax(const Costmap& m, std::vector<Vec2>& pts, const GridPlannerParams& p) {
  for (int pass = 0; pass < p.smoothing_passes; ++pass)
    for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
      const Vec2 moved = pts[i] + p.smoothing_weight * (pts[i - 1] + pts[i + 1] - 2.0 * pts[i]);
      const double before = std::min(SegmentClearance(m, pts[i - 1], pts[i]),
                                     SegmentClearance(m, pts[i], pts[i + 1]));
      const double after =
          std::min(SegmentClearance(m, pts[i - 1], moved), SegmentClearance(m, moved, pts[i + 1]));
      if (after >= std::min(p.keep_clearance_m, before)) pts[i] = moved;
    }
}

}  // namespace

double PathLength(const std::vector<Vec2>& path) {
  double len = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).Norm();
  return len;
}

double PathClearance(const Costmap& map, const std::vector<Vec2>& path) {
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < path.size(); ++i)
    least = std::min(least, SegmentClearance(map, path[i - 1], path[i]));
  return least;
}

PlanResult PlanOnGrid(const Costmap& map, Vec2 start, Vec2 goal, const GridPlannerParams& p) {
  PlanResult r;
  const GridIndex s = map.grid.CellOf(start), g = map.grid.CellOf(goal);
  if (!map.grid.Contains(s)) {
    r.status = PlanStatus::kStartOutside;
    return r;
  }
  if (!map.grid.Contains(g)) {
    r.status = PlanStatus::kGoalOutside;
    return r;
  }
  if (map.CostAt(s) == kCostLethal) {
    r.status = PlanStatus::kStartBlocked;
    return r;
  }
  if (map.CostAt(g) == kCostLethal) {
    r.status = PlanStatus::kGoalBlocked;
    return r;
  }
  const std::vector<GridIndex> cells = Search(map, s, g, p, &r.expanded);
  if (cells.empty()) {
    r.status = PlanStatus::kNoPath;
    return r;
  }
  std::vector<Vec2> pts{start};
  for (std::size_t i = 1; i + 1 < cells.size(); ++i) pts.push_back(map.grid.CentreOf(cells[i]));
  pts.push_back(goal);
  if (p.smooth && pts.size() > 2) {
    pts = Resample(Shortcut(map, pts, p.keep_clearance_m), p.sample_spacing_m);
    Relax(map, pts, p);
  }
  r.status = PlanStatus::kFound;
  r.path = std::move(pts);
  r.length_m = PathLength(r.path);
  r.min_clearance_m = PathClearance(map, r.path);
  return r;
}

std::string PlanFailureText(const PlanResult& r, Vec2 start, Vec2 goal) {
  const std::string from = fmt::format("({:.2f}, {:.2f})", start.x, start.y);
  const std::string to = fmt::format("({:.2f}, {:.2f})", goal.x, goal.y);
  switch (r.status) {
    case PlanStatus::kFound:
      return "";
    case PlanStatus::kStartOutside:
      return fmt::format("no path: the start {} is outside the map", from);
    case PlanStatus::kGoalOutside:
      return fmt::format("no path: the goal {} is outside the map", to);
    case PlanStatus::kStartBlocked:
      return fmt::format("no path: the start {} is on an occupied cell", from);
    case PlanStatus::kGoalBlocked:
      return fmt::format("no path: the goal {} is on an occupied cell", to);
    case PlanStatus::kNoPath:
      break;
  }
  return fmt::format(
      "no path from {} to {}: every route is blocked on the grid inflated by the robot's radius "
      "({} cells searched)",
      from, to, r.expanded);
}

}  // namespace ugv
