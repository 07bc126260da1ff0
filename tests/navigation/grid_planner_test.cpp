// Occupancy grids, rasterising, inflation (navigation/occupancy_grid.h) and the grid
// planner (navigation/grid_planner.h): a path when one exists, "no path" when none does,
// clearance kept by the smoothing, determinism.

#include "ugv/navigation/grid_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ugv/navigation/occupancy_grid.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;

TEST(OccupancyGrid, CirclesMarkTheCellsTheyTouch) {
  OccupancyGrid g = MakeGrid(0.1, {-1.0, -1.0, 0.0}, 20, 20);
  const Obstacle circle{{0.0, 0.0}, 0.25};
  RasteriseCircles(g, std::span<const Obstacle>(&circle, 1));
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const Vec2 c = g.CentreOf({x, y});
      // A cell whose centre is inside is occupied; one whose square is 0.08 m clear is not.
      if (c.Norm() < 0.25) {
        EXPECT_EQ(g.At({x, y}), CellState::kOccupied) << x << "," << y;
      }
      if (c.Norm() > 0.25 + 0.08) {
        EXPECT_EQ(g.At({x, y}), CellState::kFree) << x << "," << y;
      }
    }
  // A point obstacle marks its own cell.
  OccupancyGrid p = MakeGrid(0.1, {0.0, 0.0, 0.0}, 5, 5);
  const Obstacle point{{0.25, 0.35}, 0.0};
  RasteriseCircles(p, std::span<const Obstacle>(&point, 1));
  EXPECT_EQ(p.At({2, 3}), CellState::kOccupied);
  EXPECT_EQ(std::count(p.cells.begin(), p.cells.end(), CellState::kOccupied), 1);
}

TEST(OccupancyGrid, DistanceTransformIsExact) {
  // One occupied cell in the middle of a 41 x 31 grid: d = |centre offset| - half a cell.
  OccupancyGrid g = MakeGrid(0.05, {0.0, 0.0, 0.0}, 41, 31);
  g.cells[g.Index({20, 15})] = CellState::kOccupied;
  g.cells[g.Index({3, 28})] = CellState::kOccupied;
  const Costmap m = Inflate(g, {0.16, 0.35, 5.0});
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const double a = std::hypot(x - 20, y - 15), b = std::hypot(x - 3, y - 28);
      const double expected = std::max(0.0, std::min(a, b) * 0.05 - 0.025);
      EXPECT_NEAR(m.distance_m[g.Index({x, y})], expected, 1e-6) << x << "," << y;
    }
}

TEST(OccupancyGrid, InflationCostDecaysAsNav2s) {
  OccupancyGrid g = MakeGrid(0.05, {0.0, 0.0, 0.0}, 60, 3);
  for (int y = 0; y < 3; ++y) g.cells[g.Index({0, y})] = CellState::kOccupied;
  g.cells[g.Index({59, 1})] = CellState::kUnknown;
  const InflationParams p{0.16, 0.35, 5.0};
  const Costmap m = Inflate(g, p);
  EXPECT_EQ(m.CostAt({0, 1}), kCostLethal);
  for (int x = 1; x < 58; ++x) {
    const double d = x * 0.05 - 0.025;
    const int c = m.CostAt({x, 1});
    const long expected = d <= 0.16   ? kCostInscribed
                          : d <= 0.51 ? std::lround(252 * std::exp(-5.0 * (d - 0.16)))
                                      : kCostFree;
    EXPECT_EQ(c, expected) << x;
  }
  EXPECT_EQ(m.CostAt({59, 1}), kCostUnknown);
}

// A wall across the grid at x = 2 m from y = 0 up to `top`, on a 5 m x 4 m grid.
Costmap WallMap(double top_m) {
  OccupancyGrid g = MakeGrid(0.05, {0.0, 0.0, 0.0}, 100, 80);
  for (int y = 0; y < 80; ++y)
    for (int x = 39; x <= 41; ++x)
      if ((y + 0.5) * 0.05 < top_m) g.cells[g.Index({x, y})] = CellState::kOccupied;
  return Inflate(g, {0.16, 0.35, 5.0});
}

TEST(GridPlanner, FindsAPathAroundAWallThatKeepsClearance) {
  const Costmap m = WallMap(3.0);
  const PlanResult r = PlanOnGrid(m, {1.0, 1.0}, {3.0, 1.0});
  ASSERT_TRUE(r.found()) << PlanFailureText(r, {1.0, 1.0}, {3.0, 1.0});
  EXPECT_NEAR(r.path.front().x, 1.0, 1e-12);
  EXPECT_NEAR(r.path.back().x, 3.0, 1e-12);
  double top = 0.0;
  for (const Vec2& p : r.path) top = std::max(top, p.y);
  EXPECT_GT(top, 3.0 + 0.16);  // it goes over the wall's end
  EXPECT_GT(r.min_clearance_m, 0.16);
  EXPECT_NEAR(r.length_m, PathLength(r.path), 1e-12);
  // Smoothing shortens the staircase of cell centres and keeps the clearance.
  GridPlannerParams raw;
  raw.smooth = false;
  const PlanResult unsmoothed = PlanOnGrid(m, {1.0, 1.0}, {3.0, 1.0}, raw);
  EXPECT_LT(r.length_m, unsmoothed.length_m);
  EXPECT_GE(r.min_clearance_m + 1e-9, std::min(0.5, unsmoothed.min_clearance_m));
}

TEST(GridPlanner, SaysNoPathWhenTheWallClosesTheWay) {
  const Costmap m = WallMap(10.0);  // across the whole grid
  const PlanResult r = PlanOnGrid(m, {1.0, 1.0}, {3.0, 1.0});
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_TRUE(r.path.empty());
  EXPECT_GT(r.expanded, 0);
  EXPECT_THAT(PlanFailureText(r, {1.0, 1.0}, {3.0, 1.0}),
              HasSubstr("no path from (1.00, 1.00) to (3.00, 1.00)"));
  // A gap narrower than the robot is no way either: 0.25 m between wall ends.
  OccupancyGrid g = MakeGrid(0.05, {0.0, 0.0, 0.0}, 100, 80);
  for (int y = 0; y < 80; ++y)
    if (y < 38 || y > 42) g.cells[g.Index({40, y})] = CellState::kOccupied;
  EXPECT_EQ(PlanOnGrid(Inflate(g, {0.16, 0.35, 5.0}), {1.0, 1.0}, {3.0, 1.0}).status,
            PlanStatus::kNoPath);
}

TEST(GridPlanner, RefusesStartsAndGoalsOffTheGridOrOnAnObstacle) {
  const Costmap m = WallMap(3.0);
  EXPECT_EQ(PlanOnGrid(m, {-1.0, 1.0}, {3.0, 1.0}).status, PlanStatus::kStartOutside);
  EXPECT_EQ(PlanOnGrid(m, {1.0, 1.0}, {9.0, 1.0}).status, PlanStatus::kGoalOutside);
  EXPECT_EQ(PlanOnGrid(m, {2.02, 1.0}, {3.0, 1.0}).status, PlanStatus::kStartBlocked);
  const PlanResult goal = PlanOnGrid(m, {1.0, 1.0}, {2.02, 1.0});
  EXPECT_EQ(goal.status, PlanStatus::kGoalBlocked);
  EXPECT_THAT(PlanFailureText(goal, {1.0, 1.0}, {2.02, 1.0}), HasSubstr("occupied cell"));
}

TEST(GridPlanner, UnknownCellsAreCrossedOnlyWhenAllowed) {
  OccupancyGrid g = MakeGrid(0.05, {0.0, 0.0, 0.0}, 100, 40);
  for (int y = 0; y < 40; ++y) g.cells[g.Index({50, y})] = CellState::kUnknown;
  const Costmap m = Inflate(g, {0.16, 0.35, 5.0});
  EXPECT_TRUE(PlanOnGrid(m, {1.0, 1.0}, {4.0, 1.0}).found());
  GridPlannerParams p;
  p.allow_unknown = false;
  EXPECT_EQ(PlanOnGrid(m, {1.0, 1.0}, {4.0, 1.0}, p).status, PlanStatus::kNoPath);
}

TEST(GridPlanner, IsDeterministic) {
  const Costmap m = WallMap(3.0);
  const PlanResult a = PlanOnGrid(m, {1.0, 1.0}, {3.0, 1.0});
  const PlanResult b = PlanOnGrid(m, {1.0, 1.0}, {3.0, 1.0});
  ASSERT_EQ(a.path.size(), b.path.size());
  for (std::size_t i = 0; i < a.path.size(); ++i) {
    EXPECT_EQ(a.path[i].x, b.path[i].x);
    EXPECT_EQ(a.path[i].y, b.path[i].y);
  }
}

}  // namespace
}  // namespace ugv
