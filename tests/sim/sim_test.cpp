// Closed-loop simulator: missions, end conditions, determinism.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/simulator.h"

namespace ugv {
namespace {

const std::string kSrc = UGV_SOURCE_DIR;

SimOptions TwinOptions(const std::string& controller = "smc") {
  SimOptions o;
  o.controller = controller;
  o.plant = ResolvePlantSpec("twin");
  o.record = false;
  return o;
}

TEST(Mission, BuiltinsEqualTheirYamlFiles) {
  for (const std::string& name : BuiltinMissionNames()) {
    const Mission file = LoadMission(kSrc + "/config/missions/" + name + ".yaml");
    EXPECT_EQ(MissionToYaml(file), MissionToYaml(BuiltinMission(name))) << name;
  }
}

TEST(Mission, YamlRoundTrips) {
  Mission m = BuiltinMission("obstacles");
  m.obstacles[1].radius_m = 0.1;
  m.controller_settings["pid"] = {{"speed_kp", 0.5}};
  const std::string path = ugv::test::TempPath("roundtrip.yaml");
  std::ofstream(path) << MissionToYaml(m);
  EXPECT_EQ(MissionToYaml(LoadMission(path)), MissionToYaml(m));
}

TEST(Mission, UnknownKeyNamesFileAndLine) {
  const std::string path = ugv::test::TempPath("bad.yaml");
  std::ofstream(path)
      << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\napf:\n  etta: 0.1\n";
  try {
    LoadMission(path);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("line 5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("etta"), std::string::npos) << msg;
  }
}

TEST(Mission, UnknownBuiltinNameListsBuiltins) {
  try {
    ResolveMission("obstacle_free");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle-free"), std::string::npos);
  }
}

TEST(Simulator, EndsAtGoal) {
  const SimResult r = RunMission(BuiltinMission("obstacle-free"), TwinOptions());
  EXPECT_EQ(r.metrics.termination, Termination::kGoal);
  EXPECT_TRUE(r.metrics.success);
  // 0.9 m (1 m less the 0.1 m tolerance) at the twin's 0.2 m/s of the 45 % duty cap; the
  // thesis gives no time for this mission.
  EXPECT_GT(r.metrics.time_s, 3.6);
  EXPECT_LT(r.metrics.time_s, 6.0);
  EXPECT_LT(r.metrics.max_abs_cross_track_m, 0.05);
}

TEST(Simulator, RealMissionTakesAboutTheThesisSimulatedTime) {
  // Thesis §5.2: the "real" mission (0, 0) -> (1, -1) took about 7 s in simulation (9.1 s
  // on the robot). On the default (identified NARX) plant and on the twin, with every
  // controller.
  SimOptions narx;
  narx.plant = DefaultPlantSpec();
  narx.record = false;
  ASSERT_FALSE(narx.plant.IsTwin()) << "the bundled model is missing";
  for (const std::string controller : {"smc", "smc-listing", "pid"}) {
    narx.controller = controller;
    for (const SimOptions& o : {narx, TwinOptions(controller)}) {
      const SimResult r = RunMission(BuiltinMission("real"), o);
      EXPECT_TRUE(r.metrics.success) << controller << " " << o.plant.source;
      EXPECT_GE(r.metrics.time_s, 6.0) << controller << " " << o.plant.source;
      EXPECT_LE(r.metrics.time_s, 8.0) << controller << " " << o.plant.source;
    }
  }
}

// A plant whose output turns non-finite after a few steps (a diverged model).
class FailingPlant final : public PlantModel {
 public:
  double sample_time_s() const override { return 0.1; }
  void Reset() override { k_ = 0; }
  WheelSpeeds Step(const PwmCommand&) override {
    ++k_;
    WheelSpeeds w;
    w.left_rad_s = k_ < 5 ? 1.0 : std::nan("");
    w.right_rad_s = 1.0;
    return w;
  }
  std::string Describe() const override { return "failing"; }

 private:
  int k_ = 0;
};

TEST(Simulator, ANonFiniteOutputOfThePlantEndsTheMissionAsAPlantFault) {
  const Mission mission = BuiltinMission("obstacle-free");
  ClosedLoopSim sim(mission, std::make_unique<FailingPlant>(),
                    MakeController("smc", {}, mission.sample_time_s), DiffDriveParams{},
                    UncertaintySample{}, 1);
  Termination t = Termination::kRunning;
  int steps = 0;
  while (t == Termination::kRunning && steps < 100) {
    t = sim.Step(nullptr);
    ++steps;
  }
  EXPECT_EQ(t, Termination::kPlantFault);
  EXPECT_EQ(sim.metrics().termination, Termination::kPlantFault);
  EXPECT_FALSE(sim.metrics().success);
  EXPECT_STREQ(TerminationName(t), "plant-fault");
  EXPECT_TRUE(std::isfinite(sim.nav().x_m) && std::isfinite(sim.nav().y_m));  // no NaN downstream
}

TEST(Simulator, EndsInCollisionWithoutRepulsion) {
  Mission m = BuiltinMission("obstacle-free");
  m.obstacles = {{{0.5, 0.0}, 0.0}};
  m.apf.eta = 0.0;                // guidance ignores the obstacle
  m.navigation.planner = "none";  // the APF alone: no path around it
  const SimResult r = RunMission(m, TwinOptions());
  EXPECT_EQ(r.metrics.termination, Termination::kCollision);
  EXPECT_FALSE(r.metrics.success);
  EXPECT_LT(r.metrics.min_clearance_m, m.collision_radius_m);
}

TEST(Simulator, EndsAtTimeout) {
  Mission m = BuiltinMission("obstacles");
  m.timeout_s = 2.0;
  const SimResult r = RunMission(m, TwinOptions());
  EXPECT_EQ(r.metrics.termination, Termination::kTimeout);
  EXPECT_NEAR(r.metrics.time_s, 2.0, 1e-9);
}

TEST(Simulator, EndsStuckInSymmetricTrap) {
  Mission m = BuiltinMission("obstacle-free");
  m.goal_m = {3.0, 0.0};
  m.obstacles = {{{1.5, 0.0}, 0.0}};
  m.apf.eta = 0.2;
  m.apf.rho0_m = 1.0;
  m.navigation.planner = "none";  // the thesis's APF alone
  const SimResult r = RunMission(m, TwinOptions());
  EXPECT_EQ(r.metrics.termination, Termination::kStuck);
  EXPECT_GT(r.metrics.min_clearance_m, m.collision_radius_m);
  m.navigation.planner = "";  // the default with obstacles: the planner leads around it
  const SimResult planned = RunMission(m, TwinOptions());
  EXPECT_TRUE(planned.metrics.planner);
  EXPECT_EQ(planned.metrics.termination, Termination::kGoal);
}

TEST(Simulator, IdenticalSeedsGiveIdenticalTraces) {
  SimOptions o = TwinOptions("pid");
  o.record = true;
  o.seed = 42;
  o.uncertainty.wheel_speed_noise_rad_s = 0.3;
  const SimResult a = RunMission(BuiltinMission("real"), o);
  const SimResult b = RunMission(BuiltinMission("real"), o);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t k = 0; k < a.trace.size(); ++k) {
    EXPECT_EQ(a.trace[k].truth.x_m, b.trace[k].truth.x_m);
    EXPECT_EQ(a.trace[k].control.pwm.left_us, b.trace[k].control.pwm.left_us);
  }
  o.seed = 43;
  const SimResult c = RunMission(BuiltinMission("real"), o);
  EXPECT_NE(a.metrics.final_distance_m, c.metrics.final_distance_m);
}

TEST(MonteCarlo, DeterministicForSeedWhateverTheThreadCount) {
  MonteCarloOptions o;
  o.plant = ResolvePlantSpec("twin");
  o.runs = 16;
  o.seed = 5;
  o.threads = 1;
  const MonteCarloSummary one = RunMonteCarlo(BuiltinMission("obstacle-free"), o);
  o.threads = 3;
  const MonteCarloSummary three = RunMonteCarlo(BuiltinMission("obstacle-free"), o);
  ASSERT_EQ(one.per_run.size(), three.per_run.size());
  for (std::size_t i = 0; i < one.per_run.size(); ++i) {
    EXPECT_EQ(one.per_run[i].time_s, three.per_run[i].time_s);
    EXPECT_EQ(one.per_run[i].max_abs_cross_track_m, three.per_run[i].max_abs_cross_track_m);
  }
  EXPECT_EQ(one.success_rate, three.success_rate);
  // The draws differ between runs: not every run is the same mission.
  EXPECT_NE(one.per_run[0].max_abs_cross_track_m, one.per_run[1].max_abs_cross_track_m);
}

TEST(MonteCarlo, AStopSummarisesTheFinishedRunsAsPartial) {
  MonteCarloOptions o;
  o.plant = ResolvePlantSpec("twin");
  o.runs = 1000;
  o.threads = 2;
  std::atomic<bool> stop{false};
  o.stop = &stop;
  o.progress = [&](int done, int) {
    if (done >= 6) stop.store(true);
  };
  const MonteCarloSummary s = RunMonteCarlo(BuiltinMission("obstacle-free"), o);
  EXPECT_TRUE(s.partial);
  EXPECT_EQ(s.requested_runs, 1000);
  EXPECT_GE(s.runs, 6);
  EXPECT_LE(s.runs, 8);  // at most one more run per thread
  EXPECT_EQ(s.goal + s.collision + s.timeout + s.stuck + s.plant_fault, s.runs);
  EXPECT_EQ(s.max_abs_cross_track_m.count, s.runs);
  EXPECT_NEAR(s.success_rate, static_cast<double>(s.successes) / s.runs, 1e-12);
}

std::string MissionError(const Mission& m) {
  try {
    ValidateMission(m, "m.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Mission, MissionsThatCannotSucceedAreRefused) {
  Mission m = BuiltinMission("obstacle-free");
  EXPECT_EQ(MissionError(m), "");
  Mission start = m;
  start.obstacles = {{{0.1, 0.0}, 0.0}};
  EXPECT_THAT(MissionError(start),
              ::testing::HasSubstr("the start (0, 0) is in collision with obstacles[0]"));
  Mission goal = m;
  goal.obstacles = {{{5.0, 5.0}, 0.0}, {{1.0, 0.05}, 0.2}};
  EXPECT_THAT(MissionError(goal), ::testing::HasSubstr("the goal (1, 0) is inside obstacles[1]"));
  // Part of the goal tolerance is clear: allowed, with a warning.
  Mission edge = m;
  edge.obstacles = {{{1.0, 0.15}, 0.0}};
  EXPECT_EQ(MissionError(edge), "");
  ASSERT_EQ(MissionWarnings(edge).size(), 1u);
  EXPECT_THAT(MissionWarnings(edge)[0], ::testing::HasSubstr("only part of the goal tolerance"));
  Mission far = m;
  far.goal_m = {20.0, 0.0};
  far.timeout_s = 30.0;
  EXPECT_THAT(MissionError(far),
              ::testing::HasSubstr("needs at least 44.2 s, more than timeout_s = 30"));
  Mission steps = m;
  steps.timeout_s = 1e8;
  EXPECT_THAT(MissionError(steps), ::testing::HasSubstr("at most 2000000 are supported"));
  for (const auto& name : BuiltinMissionNames()) {
    EXPECT_EQ(MissionError(BuiltinMission(name)), "") << name;
    EXPECT_TRUE(MissionWarnings(BuiltinMission(name)).empty()) << name;
  }
}

TEST(Uncertainty, BundledFileEqualsDefaults) {
  const UncertaintySpec f = LoadUncertainty(kSrc + "/config/missions/uncertainty.yaml");
  const UncertaintySpec d;
  EXPECT_EQ(f.motor_gain_fraction, d.motor_gain_fraction);
  EXPECT_EQ(f.dead_zone_us.hi, d.dead_zone_us.hi);
  EXPECT_EQ(f.slip_fraction.hi, d.slip_fraction.hi);
  EXPECT_EQ(f.friction_scale.lo, d.friction_scale.lo);
  EXPECT_EQ(f.traction_scale.lo, d.traction_scale.lo);
  EXPECT_EQ(f.track_width_scale.hi, d.track_width_scale.hi);
  EXPECT_EQ(f.wheel_speed_noise_rad_s, d.wheel_speed_noise_rad_s);
}

TEST(Percentile, NearestRank) {
  EXPECT_EQ(Percentile({5, 1, 4, 2, 3}, 0.95), 5);
  EXPECT_EQ(Percentile({5, 1, 4, 2, 3}, 0.4), 2);
  EXPECT_EQ(Percentile({}, 0.5), 0);
}

}  // namespace
}  // namespace ugv
