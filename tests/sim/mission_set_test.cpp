// Mission sets (sim/mission_set.h, sim/random_obstacles.h): any-heading, seeded
// random obstacle fields with a free path, the spec syntax; smc-robust on any-heading.

#include "ugv/sim/mission_set.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>

#include "ugv/core/error.h"
#include "ugv/sim/random_obstacles.h"
#include "ugv/sim/simulator.h"

namespace ugv {
namespace {

TEST(MissionSet, AnyHeadingCombinesFourHeadingsWithAGoalInEachQuadrant) {
  const std::vector<Mission> set = ResolveMissionSet("any-heading");
  ASSERT_EQ(set.size(), 16u);
  std::set<double> headings;
  std::set<int> quadrants;
  std::set<long> bearings;
  for (const Mission& m : set) {
    EXPECT_TRUE(m.obstacles.empty()) << m.name;
    headings.insert(m.start.psi_rad);
    quadrants.insert((m.goal_m.x > 0 ? 0 : 1) + (m.goal_m.y > 0 ? 0 : 2));
    const double distance = m.goal_m.Norm();
    EXPECT_GE(distance, 1.0) << m.name;
    EXPECT_LE(distance, 2.0) << m.name;
    const double bearing = AngleDiff(std::atan2(m.goal_m.y, m.goal_m.x), m.start.psi_rad);
    bearings.insert(std::lround(bearing * 180.0 / kPi));
  }
  EXPECT_THAT(headings, ::testing::ElementsAre(-kPi / 2, 0.0, kPi / 2, kPi));
  EXPECT_EQ(quadrants.size(), 4u);
  EXPECT_EQ(bearings.size(), 16u);  // no two missions are the same geometry turned
}

TEST(MissionSet, APlainNameOrFileGivesOneMissionAndBadSpecsAreInputErrors) {
  ASSERT_EQ(ResolveMissionSet("obstacles").size(), 1u);
  EXPECT_EQ(ResolveMissionSet("obstacles")[0].obstacles.size(), 4u);
  EXPECT_EQ(ResolveMissionSet(std::string(UGV_SOURCE_DIR) + "/config/missions/real.yaml")[0].name,
            "real");
  EXPECT_EQ(ResolveMissionSet("random-obstacles").size(), 20u);
  EXPECT_THAT([] { ResolveMissionSet("any-headings"); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::HasSubstr("random-obstacles[:COUNT[:SEED]]")));
  EXPECT_THAT([] { ResolveMissionSet("random-obstacles:x"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("COUNT 'x'")));
  EXPECT_THAT([] { ResolveMissionSet("random-obstacles:0:1"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("COUNT = 0")));
  EXPECT_THAT([] { ResolveMissionSet("random-obstacles:2:1:3"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("at most COUNT and SEED")));
  EXPECT_THROW(ResolveMissionSet("any-heading:2"), InputError);
}

TEST(RandomObstacles, AFieldDependsOnlyOnItsSeedAndIndex) {
  const std::vector<Mission> a = ResolveMissionSet("random-obstacles:6:7");
  const std::vector<Mission> b = RandomObstacleMissions(10, 7);
  ASSERT_EQ(a.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(MissionToYaml(a[i]), MissionToYaml(b[i]));
  EXPECT_EQ(a[3].name, "random-obstacles-7-3");
  EXPECT_NE(MissionToYaml(RandomObstacleField(8, 3).mission), MissionToYaml(a[3]));
}

// Breadth-first search on a 5 cm grid: is there a path from start to goal whose
// cells are all farther than collision_radius_m from every obstacle surface?
bool GridPathExists(const Mission& m) {
  const double h = 0.05;
  const double x0 = std::min(m.start.x_m, m.goal_m.x) - 2.0,
               y0 = std::min(m.start.y_m, m.goal_m.y) - 2.0;
  const int nx = static_cast<int>((std::max(m.start.x_m, m.goal_m.x) + 2.0 - x0) / h) + 1;
  const int ny = static_cast<int>((std::max(m.start.y_m, m.goal_m.y) + 2.0 - y0) / h) + 1;
  auto cell = [&](Vec2 p) {
    return std::pair<int, int>{static_cast<int>(std::lround((p.x - x0) / h)),
                               static_cast<int>(std::lround((p.y - y0) / h))};
  };
  auto free = [&](int i, int j) {
    return ObstacleClearance(m, {x0 + i * h, y0 + j * h}) > m.collision_radius_m;
  };
  std::vector<char> seen(static_cast<std::size_t>(nx * ny), 0);
  const auto [si, sj] = cell(m.start.Position());
  const auto [gi, gj] = cell(m.goal_m);
  std::deque<std::pair<int, int>> queue{{si, sj}};
  seen[static_cast<std::size_t>(sj * nx + si)] = 1;
  while (!queue.empty()) {
    const auto [i, j] = queue.front();
    queue.pop_front();
    if (i == gi && j == gj) return true;
    const int di[] = {1, -1, 0, 0}, dj[] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int a = i + di[k], b = j + dj[k];
      if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
      char& s = seen[static_cast<std::size_t>(b * nx + a)];
      if (s || !free(a, b)) continue;
      s = 1;
      queue.emplace_back(a, b);
    }
  }
  return false;
}

TEST(RandomObstacles, EveryFieldHasAFreePathAndPassesTheMissionChecks) {
  const RandomFieldParams p;
  std::set<std::size_t> counts;
  int fields_blocking_the_straight_line = 0;
  for (int i = 0; i < 60; ++i) {
    const RandomField f = RandomObstacleField(3, i);
    const Mission& m = f.mission;
    EXPECT_NO_THROW(ValidateMission(m, m.name));
    EXPECT_TRUE(MissionWarnings(m).empty()) << m.name;
    for (const Obstacle& o : m.obstacles)
      EXPECT_GE(DistanceToPath(f.free_path, o.position_m) - o.radius_m,
                p.free_path_clearance_m - 1e-12)
          << m.name;
    EXPECT_TRUE(GridPathExists(m)) << m.name;  // independent of the generator's path
    counts.insert(m.obstacles.size());
    const std::array<Vec2, 3> straight = {m.start.Position(), 0.5 * m.goal_m, m.goal_m};
    for (const Obstacle& o : m.obstacles)
      if (DistanceToPath(straight, o.position_m) - o.radius_m < m.collision_radius_m) {
        ++fields_blocking_the_straight_line;
        break;
      }
  }
  EXPECT_GE(counts.size(), 5u);                      // the count is random
  EXPECT_GE(fields_blocking_the_straight_line, 10);  // the straight line is often blocked
}

SimOptions Plant(const std::string& source) {
  SimOptions o;
  o.controller = "smc-robust";
  o.plant = source == "narx" ? DefaultPlantSpec() : ResolvePlantSpec(source);
  o.record = false;
  return o;
}

TEST(MissionSet, SmcRobustReachesEveryAnyHeadingGoalOnTheNarxPlantAndTheTwin) {
  for (const std::string plant : {"narx", "twin"}) {
    const SimOptions o = Plant(plant);
    if (plant == "narx") {
      ASSERT_FALSE(o.plant.IsTwin()) << "the bundled model is missing";
    }
    for (const Mission& m : AnyHeadingMissions()) {
      const SimResult r = RunMission(m, o);
      EXPECT_TRUE(r.metrics.success)
          << plant << " " << m.name << ": " << TerminationName(r.metrics.termination);
    }
  }
}

}  // namespace
}  // namespace ugv
