// OMPL's sampling planners against the grid A* on the same inflated costmaps
// (docs/navigation.md, "Choosing the planner"): path length, planning time, success and
// the spread of the length over seeds. Built only when OMPL is installed
// (libompl-dev): ninja -C build planner_comparison && build/bin/planner_comparison

#include <fmt/format.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "ugv/navigation/grid_planner.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/random_obstacles.h"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

struct Outcome {
  bool found = false;
  double length_m = 0.0;
  double time_s = 0.0;
  double clearance_m = 0.0;
};

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// `planner` 0: RRTConnect + simplifier (to the first solution), 1: RRT*, 2: PRM* (for
// `budget_s`, then the simplifier).
Outcome Ompl(const ugv::Costmap& map, ugv::Vec2 start, ugv::Vec2 goal, int planner, double budget_s,
             unsigned seed) {
  ompl::RNG::setSeed(seed);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  const ugv::OccupancyGrid& g = map.grid;
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, g.origin.x_m);
  bounds.setHigh(0, g.origin.x_m + g.width * g.resolution_m);
  bounds.setLow(1, g.origin.y_m);
  bounds.setHigh(1, g.origin.y_m + g.height * g.resolution_m);
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  ss.setStateValidityChecker([&map](const ob::State* s) {
    const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
    const ugv::GridIndex c = map.grid.CellOf({v->values[0], v->values[1]});
    return map.grid.Contains(c) && map.CostAt(c) < ugv::kCostInscribed;
  });
  // Motions checked every half cell.
  ss.getSpaceInformation()->setStateValidityCheckingResolution(0.5 * g.resolution_m /
                                                               space->getMaximumExtent());
  ob::ScopedState<> a(space), b(space);
  a[0] = start.x;
  a[1] = start.y;
  b[0] = goal.x;
  b[1] = goal.y;
  ss.setStartAndGoalStates(a, b, 0.05);
  ss.getProblemDefinition()->setOptimizationObjective(
      std::make_shared<ob::PathLengthOptimizationObjective>(ss.getSpaceInformation()));
  if (planner == 0) ss.setPlanner(std::make_shared<og::RRTConnect>(ss.getSpaceInformation()));
  if (planner == 1) ss.setPlanner(std::make_shared<og::RRTstar>(ss.getSpaceInformation()));
  if (planner == 2) ss.setPlanner(std::make_shared<og::PRMstar>(ss.getSpaceInformation()));
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus st = ss.solve(budget_s);
  Outcome o;
  o.found = st == ob::PlannerStatus::EXACT_SOLUTION;
  if (o.found) {
    og::PathGeometric& path = ss.getSolutionPath();
    og::PathSimplifier simplifier(ss.getSpaceInformation());
    simplifier.simplifyMax(path);
    o.length_m = path.length();
    std::vector<ugv::Vec2> pts;
    for (const ob::State* state : path.getStates()) {
      const auto* v = state->as<ob::RealVectorStateSpace::StateType>();
      pts.push_back({v->values[0], v->values[1]});
    }
    o.clearance_m = ugv::PathClearance(map, pts);
  }
  o.time_s = Seconds(t0);
  return o;
}

struct Row {
  std::string name;
  ugv::Mission mission;
};

void Compare(const Row& row) {
  ugv::Mission m = row.mission;
  m.navigation.planner = "grid";
  const auto world = ugv::BuildNavigationWorld(m);
  const auto t0 = std::chrono::steady_clock::now();
  ugv::PlanResult grid;
  for (int i = 0; i < 10; ++i) grid = ugv::PlanOnGrid(world->costmap, m.start.Position(), m.goal_m);
  const double grid_s = Seconds(t0) / 10;
  fmt::print(
      "{:<22} grid A*+smoothing   found {}  length {:.3f} m  clearance {:.2f} m  time "
      "{:.2f} ms  (same on every run)\n",
      row.name, grid.found(), grid.length_m, grid.min_clearance_m, 1e3 * grid_s);
  const char* names[] = {"RRTConnect+simplify", "RRT* 0.2 s+simplify", "PRM* 0.2 s+simplify"};
  for (int p = 0; p < 3; ++p) {
    std::vector<double> lengths;
    double time = 0.0;
    int found = 0;
    double clearance = 1e9;
    const int seeds = 10;
    for (int s = 1; s <= seeds; ++s) {
      const Outcome o =
          Ompl(world->costmap, m.start.Position(), m.goal_m, p, p == 0 ? 5.0 : 0.2, s);
      time += o.time_s;
      if (o.found) {
        ++found;
        lengths.push_back(o.length_m);
        clearance = std::min(clearance, o.clearance_m);
      }
    }
    std::sort(lengths.begin(), lengths.end());
    fmt::print(
        "{:<22} {:<19} found {}/{}  length {:.3f} .. {:.3f} m  clearance {:.2f} m  time {:.2f} "
        "ms (mean)\n",
        "", names[p], found, seeds, lengths.empty() ? 0.0 : lengths.front(),
        lengths.empty() ? 0.0 : lengths.back(), clearance, 1e3 * time / seeds);
  }
}

}  // namespace

int main() {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  std::vector<Row> rows = {{"obstacles", ugv::BuiltinMission("obstacles")},
                           {"u-trap", ugv::UTrapMissions().front()},
                           {"maze", ugv::MazeMissions().front()}};
  for (int i = 0; i < 3; ++i)
    rows.push_back(
        {fmt::format("random-obstacles-1-{}", i), ugv::RandomObstacleField(1, i).mission});
  for (const Row& r : rows) Compare(r);
  return 0;
}
