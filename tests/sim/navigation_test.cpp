// Missions with the global planner (sim/mission_navigation.h, sim/mission_navigator.h):
// the U-trap and the maze reached, recoveries triggered and bounded, determinism, the
// APF alone unchanged by `planner: none`, maps as obstacles, mission-file keys.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission_navigator.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/random_obstacles.h"
#include "ugv/sim/simulator.h"
#include "ugv/sim/stop_reason.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;

SimOptions Narx(const std::string& controller) {
  SimOptions o;
  o.controller = controller;
  o.plant = DefaultPlantSpec();
  return o;
}

TEST(Navigation, UTrapAndMazeAreReachedByPidAndSmcRobustOnTheNarxPlant) {
  for (const std::string controller : {"pid", "smc-robust"})
    for (const Mission& m : {UTrapMissions().front(), MazeMissions().front()}) {
      const SimResult r = RunMission(m, Narx(controller));
      EXPECT_EQ(r.metrics.termination, Termination::kGoal) << m.name << " " << controller;
      EXPECT_GT(r.metrics.min_clearance_m, m.collision_radius_m) << m.name << " " << controller;
      EXPECT_TRUE(r.metrics.planner);
      EXPECT_FALSE(r.planned_path.empty());
    }
}

// The corridor: 1.2 m wide with a bend, its six obstacles 0.3 m either side of the centre
// line; the APF repulses them towards walls it does not see.
TEST(Navigation, TheCorridorIsReachedByPidAndSmcRobustOnBothPlants) {
  const Mission m = CorridorMissions().front();
  EXPECT_TRUE(PlannerEnabled(m));
  for (const std::string plant : {"narx", "twin"})
    for (const std::string controller : {"pid", "smc-robust"}) {
      SimOptions o = Narx(controller);
      if (plant == "twin") o.plant = ResolvePlantSpec("twin");
      const SimResult r = RunMission(m, o);
      EXPECT_EQ(r.metrics.termination, Termination::kGoal) << plant << " " << controller;
      EXPECT_GT(r.metrics.min_clearance_m, 0.2) << plant << " " << controller;
      EXPECT_LT(r.metrics.final_distance_m, 0.15) << plant << " " << controller;
    }
}

TEST(Navigation, TheApfAloneStopsInTheUTrap) {
  Mission m = UTrapMissions().front();
  m.navigation.planner = "none";
  for (const std::string controller : {"pid", "smc-robust"}) {
    const SimResult r = RunMission(m, Narx(controller));
    EXPECT_NE(r.metrics.termination, Termination::kGoal) << controller;
    EXPECT_FALSE(r.metrics.planner);
  }
}

// `planner: none` is the thesis's APF alone on odometry: the figures of the thesis table in
// docs/simulation.md ("Results: three missions x three controllers", NARX, smc).
TEST(Navigation, PlannerNoneGivesTheThesisFiguresOnObstacles) {
  Mission m = BuiltinMission("obstacles");
  m.navigation.planner = "none";
  const SimResult r = RunMission(m, Narx("smc"));
  EXPECT_FALSE(r.metrics.planner);
  EXPECT_EQ(r.metrics.termination, Termination::kGoal);
  EXPECT_NEAR(r.metrics.time_s, 33.0, 1e-9);
  EXPECT_NEAR(r.metrics.path_length_m, 6.736, 5e-4);
  EXPECT_NEAR(r.metrics.min_clearance_m, 0.566, 5e-4);
  EXPECT_NEAR(r.metrics.max_abs_cross_track_m, 0.1634, 5e-5);
  for (const SimSample& s : r.trace) {  // odometry: on the nominal NARX plant the truth
    EXPECT_EQ(s.nav.x_m, s.truth.x_m);
    EXPECT_EQ(s.nav.psi_rad, s.truth.psi_rad);
  }
  EXPECT_THAT(MissionToYaml(m), HasSubstr("planner: none"));
}

// With obstacles or a map and no `planner:` key the planner runs; without either the
// mission is the APF alone, bit for bit as with `planner: none`.
TEST(Navigation, ThePlannerRunsByDefaultWhenAMissionHasObstacles) {
  const Mission obstacles = BuiltinMission("obstacles");
  EXPECT_TRUE(PlannerEnabled(obstacles));
  EXPECT_NE(obstacles.world, nullptr);  // built once, shared by every run
  const SimResult planned = RunMission(obstacles, Narx("smc-robust"));
  EXPECT_TRUE(planned.metrics.planner);
  EXPECT_EQ(planned.metrics.termination, Termination::kGoal);
  EXPECT_THAT(MissionToYaml(obstacles), ::testing::Not(HasSubstr("planner")));

  const Mission plain = BuiltinMission("real");
  EXPECT_FALSE(PlannerEnabled(plain));
  Mission none = plain;
  none.navigation.planner = "none";
  const SimResult a = RunMission(plain, Narx("smc-robust"));
  const SimResult b = RunMission(none, Narx("smc-robust"));
  EXPECT_FALSE(a.metrics.planner);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    EXPECT_EQ(a.trace[i].truth.x_m, b.trace[i].truth.x_m);
    EXPECT_EQ(a.trace[i].control.pwm.left_us, b.trace[i].control.pwm.left_us);
  }
  EXPECT_THAT(MissionToYaml(plain), ::testing::Not(HasSubstr("navigation")));
}

// The robot inside a closed ring of obstacles: no path, every recovery runs its bound.
Mission BoxedIn(int max_each) {
  Mission m;
  m.name = "boxed-in";
  m.goal_m = {3.0, 0.0};
  m.timeout_s = 300.0;
  m.navigation.planner = "grid";
  m.navigation.recovery.max_each = max_each;
  for (int k = 0; k < 16; ++k) {
    const double a = 2.0 * kPi * k / 16;
    m.obstacles.push_back({{0.9 * std::cos(a), 0.9 * std::sin(a)}, 0.2});
  }
  ValidateMission(m, m.name);
  return m;
}

TEST(Navigation, ABoxedInRobotRunsEachRecoveryAtMostNTimesThenStops) {
  for (const int n : {1, 2}) {
    const SimResult r = RunMission(BoxedIn(n), Narx("smc-robust"));
    EXPECT_EQ(r.metrics.termination, Termination::kStuck);
    EXPECT_EQ(r.metrics.stop.cause, StopCause::kNoPath);
    for (int k = 0; k < kRecoveryKinds; ++k) EXPECT_EQ(r.metrics.recoveries[k], n) << k;
    const std::string text = StopReasonText(r.metrics.stop);
    EXPECT_THAT(text, HasSubstr("no path from"));
    EXPECT_THAT(text, HasSubstr(fmt::format("recoveries run: replan {0}, spin {0}, back-up {0}, "
                                            "wait {0} (at most {0} each)",
                                            n)));
    // The trace says which recovery ran, in the order spin, back up, wait (replan is instant).
    std::vector<int> kinds;
    for (const SimSample& s : r.trace)
      if (s.recovery != 0 && (kinds.empty() || kinds.back() != s.recovery))
        kinds.push_back(s.recovery);
    std::vector<int> expected;
    for (int i = 0; i < n; ++i) expected.insert(expected.end(), {2, 3, 4});
    EXPECT_EQ(kinds, expected);
    EXPECT_GT(r.metrics.min_clearance_m, 0.16);
  }
}

TEST(Navigation, ProgressCheckerNeedsTheRadiusWithinTheAllowance) {
  const ProgressCheckerParams p{0.5, 10.0};
  ProgressChecker c;
  c.Reset(0.0, {0.0, 0.0});
  EXPECT_FALSE(c.Stuck(p, 9.9, {0.4, 0.0}));
  EXPECT_TRUE(c.Stuck(p, 10.1, {0.45, 0.0}));
  EXPECT_FALSE(c.Stuck(p, 10.2, {0.6, 0.0}));  // moved: the window starts again
  EXPECT_FALSE(c.Stuck(p, 20.1, {0.6, 0.0}));
  EXPECT_TRUE(c.Stuck(p, 20.3, {0.6, 0.0}));
}

TEST(Navigation, RandomFieldsWithThePlannerAreReachedWithoutCollision) {
  std::vector<Mission> set = RandomObstacleMissions(60, 1);
  for (const std::string controller : {"pid", "smc-robust"}) {
    int reached = 0;
    for (Mission m : set) {
      m.navigation.planner = "grid";
      const SimResult r = RunMission(m, Narx(controller));
      EXPECT_NE(r.metrics.termination, Termination::kCollision) << m.name << " " << controller;
      reached += r.metrics.success;
    }
    EXPECT_EQ(reached, 60) << controller;
  }
}

TEST(Navigation, MonteCarloWithThePlannerIsDeterministicPerSeed) {
  Mission m = UTrapMissions().front();
  MonteCarloOptions o;
  o.controller = "smc-robust";
  o.plant = DefaultPlantSpec();
  o.runs = 8;
  o.seed = 5;
  o.threads = 2;
  const MonteCarloSummary a = RunMonteCarlo(m, o);
  o.threads = 1;
  const MonteCarloSummary b = RunMonteCarlo(m, o);
  ASSERT_EQ(a.per_run.size(), b.per_run.size());
  for (std::size_t i = 0; i < a.per_run.size(); ++i) {
    EXPECT_EQ(a.per_run[i].path_length_m, b.per_run[i].path_length_m) << i;
    EXPECT_EQ(a.per_run[i].recoveries, b.per_run[i].recoveries) << i;
  }
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// A 4 m x 2 m map with a wall at x in [2, 2.2] m from y = 0 up to 1.5 m.
std::string WallMapFile() {
  const std::string dir = test::TempDirOfThisProcess();
  std::string pgm = "P2\n40 20\n255\n";
  for (int row = 0; row < 20; ++row) {
    const int y = 19 - row;
    for (int x = 0; x < 40; ++x) pgm += (x >= 20 && x < 22 && y < 15) ? "0 " : "255 ";
    pgm += "\n";
  }
  WriteText(dir + "/wall.pgm", pgm);
  WriteText(dir + "/wall.yaml", "image: wall.pgm\nresolution: 0.1\norigin: [0.0, -1.0, 0.0]\n");
  return dir + "/wall.yaml";
}

TEST(Navigation, AMapsCellsAreObstaclesForTheAPFAloneAndThePlanner) {
  Mission m;
  m.name = "wall";
  m.start = {0.5, -0.5, 0.0};
  m.goal_m = {3.5, -0.5};
  m.timeout_s = 120.0;
  m.map = LoadMapLayer(WallMapFile());
  ValidateMission(m, m.name);
  std::size_t i = 0;
  EXPECT_NEAR(ObstacleClearance(m, {1.5, -0.5}, &i), 0.45, 1e-6);  // 0.5 m to the wall's face
  EXPECT_EQ(ObstacleLabel(m, i), "the map");
  m.navigation.planner = "none";  // the APF does not see the map: it drives into the wall
  EXPECT_EQ(RunMission(m, Narx("pid")).metrics.termination, Termination::kCollision);
  m.navigation.planner = "";  // a map turns the planner on
  EXPECT_TRUE(PlannerEnabled(m));
  const SimResult r = RunMission(m, Narx("pid"));
  EXPECT_EQ(r.metrics.termination, Termination::kGoal);
  EXPECT_GT(r.metrics.min_clearance_m, m.collision_radius_m);
  // The start on the wall is refused, naming the map.
  m.start = {2.1, -0.5, 0.0};
  try {
    ValidateMission(m, "wall");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("in collision with the map"));
  }
}

TEST(Navigation, MissionFilesTakePlannerMapAndNavigationKeys) {
  const std::string dir = test::TempDirOfThisProcess();
  WallMapFile();
  WriteText(dir + "/m.yaml",
            "version: 1\nstart: {x_m: 0.5, y_m: -0.5}\ngoal: {x_m: 3.5, y_m: -0.5}\n"
            "planner: grid\nmap: wall.yaml\nnavigation: {lookahead_m: 0.4, max_recoveries_each: 3}"
            "\n");
  const Mission m = LoadMission(dir + "/m.yaml");
  EXPECT_EQ(m.navigation.planner, "grid");
  EXPECT_DOUBLE_EQ(m.navigation.lookahead_m, 0.4);
  EXPECT_EQ(m.navigation.recovery.max_each, 3);
  ASSERT_NE(m.map, nullptr);
  ASSERT_NE(m.world, nullptr);
  EXPECT_TRUE(m.world->initial.found());
  // Written and read back, the same mission.
  WriteText(dir + "/again.yaml", MissionToYaml(m));
  const Mission again = LoadMission(dir + "/again.yaml");
  EXPECT_EQ(again.navigation, m.navigation);
  EXPECT_EQ(MissionToYaml(again), MissionToYaml(m));

  WriteText(dir + "/bad.yaml",
            "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\nplanner: rrt\n");
  EXPECT_THROW(
      {
        try {
          LoadMission(dir + "/bad.yaml");
        } catch (const InputError& e) {
          EXPECT_THAT(e.what(), HasSubstr("bad.yaml (line 4): planner 'rrt' is not one of"));
          throw;
        }
      },
      InputError);
  WriteText(dir + "/key.yaml",
            "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\nnavigation:\n"
            "  lookahead: 1\n");
  EXPECT_THROW(LoadMission(dir + "/key.yaml"), InputError);
}

}  // namespace
}  // namespace ugv
