#include <benchmark/benchmark.h>

#include "ugv/navigation/grid_planner.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/random_obstacles.h"

namespace {

ugv::Mission WithPlanner(ugv::Mission m) {
  m.navigation.planner = "grid";
  m.world.reset();
  return m;
}

// The planning world of a mission: rasterising (or the map), inflation and the plan from
// the start, as every mission with a planner does once.
void BuildWorld(benchmark::State& state, const ugv::Mission& m) {
  for (auto _ : state) benchmark::DoNotOptimize(ugv::BuildNavigationWorld(m));
}
void BM_PlanWorldObstacles(benchmark::State& s) {
  BuildWorld(s, WithPlanner(ugv::BuiltinMission("obstacles")));
}
void BM_PlanWorldUTrap(benchmark::State& s) { BuildWorld(s, ugv::UTrapMissions().front()); }
void BM_PlanWorldMaze(benchmark::State& s) { BuildWorld(s, ugv::MazeMissions().front()); }
void BM_PlanWorldRandomField(benchmark::State& s) {
  BuildWorld(s, WithPlanner(ugv::RandomObstacleField(1, 3).mission));
}
BENCHMARK(BM_PlanWorldObstacles);
BENCHMARK(BM_PlanWorldUTrap);
BENCHMARK(BM_PlanWorldMaze);
BENCHMARK(BM_PlanWorldRandomField);

// A replan alone (A* and smoothing on a built costmap), as a recovery does.
void BM_ReplanMaze(benchmark::State& state) {
  const ugv::Mission m = ugv::MazeMissions().front();
  const auto world = ugv::BuildNavigationWorld(m);
  for (auto _ : state)
    benchmark::DoNotOptimize(ugv::PlanOnGrid(world->costmap, m.start.Position(), m.goal_m));
}
BENCHMARK(BM_ReplanMaze);

}  // namespace
