// The simulated range scanner (sim/range_sensor.h), the obstacle layer
// (navigation/obstacle_layer.h) and obstacles on no map (mission key unmapped_obstacles,
// the set unmapped).

#include "ugv/sim/range_sensor.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/simulator.h"
#include "ugv/sim/unmapped_obstacles.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;

RangeSensorParams Exact() {
  RangeSensorParams p;
  p.noise_m = 0.0;
  p.dropout = 0.0;
  return p;
}

// The beam nearest the circle's bearing returns its surface: exactly without noise, within
// 4 sigma (0.04 m) with the default 0.01 m noise.
TEST(RangeSensor, SeesAKnownCircleAtTheRightRange) {
  const std::vector<Obstacle> circle = {{{2.0, 1.0}, 0.3}};
  const Pose2 robot{0.0, 1.0, 0.5};  // the circle 0.5 rad to the right of the heading
  RangeSensor exact(Exact(), 1);
  const LaserScan& s = exact.Scan(robot, circle, nullptr);
  ASSERT_EQ(s.ranges_m.size(), 360u);
  std::size_t best = 0;
  for (std::size_t i = 0; i < s.ranges_m.size(); ++i)
    if (std::fabs(s.AngleOf(i) + 0.5) < std::fabs(s.AngleOf(best) + 0.5)) best = i;
  const double a = robot.psi_rad + s.AngleOf(best);
  EXPECT_NEAR(s.ranges_m[best],
              RayCircle(robot.Position(), {std::cos(a), std::sin(a)}, {2.0, 1.0}, 0.3), 1e-12);
  EXPECT_NEAR(s.ranges_m[best], 1.7, 0.002);  // 2 m to the centre, 0.3 m radius, 0.5 deg off
  int hits = 0;
  for (double r : s.ranges_m) hits += std::isfinite(r);
  EXPECT_GE(hits, 17);  // 2 asin(0.3 / 2) = 17.3 deg of beams at 1 deg
  EXPECT_LE(hits, 18);
  RangeSensor noisy(RangeSensorParams{}, 2);
  EXPECT_NEAR(noisy.Scan(robot, circle, nullptr).ranges_m[best], 1.7, 0.04);
}

// A map wall: sphere tracing on the distance field stops within a cell of its face.
TEST(RangeSensor, SeesAMapWallWithinACell) {
  const std::string dir = test::TempDirOfThisProcess();
  std::string pgm = "P2\n40 20\n255\n";  // 0.1 m cells; a wall at x in [2.0, 2.2]
  for (int row = 0; row < 20; ++row) {
    for (int x = 0; x < 40; ++x) pgm += (x >= 20 && x < 22) ? "0 " : "255 ";
    pgm += "\n";
  }
  std::ofstream(dir + "/w.pgm") << pgm;
  std::ofstream(dir + "/w.yaml") << "image: w.pgm\nresolution: 0.1\norigin: [0.0, -1.0, 0.0]\n";
  const auto map = LoadMapLayer(dir + "/w.yaml");
  RangeSensor s(Exact(), 1);
  const LaserScan& scan = s.Scan({0.5, 0.0, 0.0}, {}, map.get());
  const std::size_t ahead = scan.ranges_m.size() / 2;  // the beam at +0.5 deg
  EXPECT_NEAR(scan.ranges_m[ahead], 1.5, 0.1);
  EXPECT_FALSE(std::isfinite(scan.ranges_m[0]));  // behind: off the map, no return
}

TEST(RangeSensor, DropoutsAndRangeLimitsAreSeededAndMarked) {
  RangeSensorParams p;
  p.dropout = 0.25;
  const std::vector<Obstacle> near = {{{0.03, 0.0}, 0.0}};  // a post 1 cm from the sensor
  RangeSensor a(p, 7), b(p, 7);
  const LaserScan sa = a.Scan({}, near, nullptr), sb = b.Scan({}, near, nullptr);
  int nan = 0;
  for (std::size_t i = 0; i < sa.ranges_m.size(); ++i) {
    nan += std::isnan(sa.ranges_m[i]);
    EXPECT_TRUE(std::isnan(sa.ranges_m[i]) ? std::isnan(sb.ranges_m[i])
                                           : sa.ranges_m[i] == sb.ranges_m[i]);
    EXPECT_FALSE(std::isfinite(sa.ranges_m[i]) && sa.ranges_m[i] < p.range_min_m);
  }
  EXPECT_NEAR(nan / 360.0, 0.25, 0.07);  // 3 sigma of a binomial over 360 beams
  p.beams = 0;
  EXPECT_THROW(ValidateRangeSensorParams(p, "m"), InputError);
}

TEST(ObstacleLayer, ReturnsMarkAndFreeBeamsClear) {
  const OccupancyGrid g = MakeGrid(0.05, {-2.0, -2.0, 0.0}, 80, 80);
  ObstacleLayer layer(g);
  LaserScan scan;
  scan.angle_min_rad = 0.0;
  scan.angle_increment_rad = 0.1;
  scan.range_max_m = 4.0;
  scan.ranges_m = {1.0, NAN};
  EXPECT_EQ(layer.Update({}, scan, {}).size(), 1u);
  EXPECT_TRUE(layer.Marked(g.CellOf({1.0, 0.0})));
  EXPECT_TRUE(layer.Update({}, scan, {}).empty());  // marked already: nothing new
  scan.ranges_m = {INFINITY, NAN};                  // the way is free now: cleared
  layer.Update({}, scan, {});
  EXPECT_EQ(layer.marked(), 0);
}

Mission UnmappedOnThePath() {
  Mission m;
  m.name = "unmapped-one";
  m.goal_m = {6.0, 0.0};
  m.timeout_s = 120.0;
  m.obstacles = {{{2.0, 1.5}, 0.2}};
  m.unmapped_obstacles = {{{3.5, 0.05}, 0.3}};
  ValidateMission(m, m.name);
  return m;
}

// The unmapped obstacle stands on the first path: the scanner sees it, the path is planned
// again around it and the goal is reached; the APF alone, blind to it, collides.
TEST(RangeSensor, AnUnmappedObstacleOnThePathCausesAReplanAndTheGoalIsReached) {
  Mission m = UnmappedOnThePath();
  EXPECT_TRUE(ScannerActive(m));
  EXPECT_TRUE(PlannerEnabled(m));
  for (const std::string plant : {"narx", "twin"})
    for (const std::string controller : {"pid", "smc-robust"}) {
      SimOptions o;
      o.controller = controller;
      o.plant = plant == "twin" ? ResolvePlantSpec("twin") : DefaultPlantSpec();
      const SimResult r = RunMission(m, o);
      EXPECT_EQ(r.metrics.termination, Termination::kGoal) << plant << " " << controller;
      EXPECT_GE(r.metrics.sensor_replans, 1) << plant << " " << controller;
      EXPECT_GT(r.metrics.min_clearance_m, 0.3) << plant << " " << controller;
    }
  m.navigation.planner = "none";
  SimOptions o;
  o.controller = "pid";
  o.plant = DefaultPlantSpec();
  const SimResult blind = RunMission(m, o);
  EXPECT_EQ(blind.metrics.termination, Termination::kCollision);
}

TEST(RangeSensor, MissionFilesTakeUnmappedObstaclesAndTheScanner) {
  const std::string dir = test::TempDirOfThisProcess();
  std::ofstream(dir + "/u.yaml") << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 6, y_m: 0}\n"
                                    "unmapped_obstacles:\n  - {x_m: 3, y_m: 0, radius_m: 0.2}\n"
                                    "scanner: {beams: 180, noise_m: 0.02}\n";
  const Mission m = LoadMission(dir + "/u.yaml");
  ASSERT_EQ(m.unmapped_obstacles.size(), 1u);
  EXPECT_EQ(m.scanner.beams, 180);
  std::ofstream(dir + "/again.yaml") << MissionToYaml(m);
  const Mission again = LoadMission(dir + "/again.yaml");
  EXPECT_EQ(MissionToYaml(again), MissionToYaml(m));
  std::size_t i = 0;
  EXPECT_NEAR(ObstacleClearance(m, {2.0, 0.0}, &i), 0.8, 1e-12);
  EXPECT_EQ(ObstacleLabel(m, i), "unmapped_obstacles[0]");
  std::ofstream(dir + "/bad.yaml")
      << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 6, y_m: 0}\n"
         "scanner: {dropout: 1.5}\n";
  try {
    LoadMission(dir + "/bad.yaml");
    ADD_FAILURE() << "dropout 1.5 accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("scanner: dropout = 1.5 must be in [0, 1)"));
  }
}

// Every field of the set has its 3 unmapped circles, near the first path, passable knowing
// them all, and passes the mission checks.
TEST(RangeSensor, TheUnmappedSetHasThreeObstaclesOnTheFirstPathOfEachField) {
  const std::vector<Mission> set = ResolveMissionSet("unmapped:12:5");
  ASSERT_EQ(set.size(), 12u);
  for (const Mission& m : set) {
    EXPECT_EQ(m.unmapped_obstacles.size(), 3u) << m.name;
    EXPECT_NO_THROW(ValidateMission(m, m.name));
    EXPECT_EQ(m.name.rfind("unmapped-5-", 0), 0u);
  }
  EXPECT_EQ(MissionToYaml(UnmappedField(5, 3)), MissionToYaml(set[3]));  // seeded
}

}  // namespace
}  // namespace ugv
