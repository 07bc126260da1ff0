// Why a mission stopped (sim/stop_reason.h): each cause on a case that shows it.

#include "ugv/sim/stop_reason.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "test_temp.h"
#include "ugv/sim/simulator.h"

namespace ugv {
namespace {

SimOptions Twin(const std::string& controller) {
  SimOptions o;
  o.controller = controller;
  o.plant = ResolvePlantSpec("twin");
  o.record = false;
  return o;
}

// The goal 90 deg to the left: eq. 4.4 with |omega_c| <= 0.1 and v_c >= 0 commands
// +-2000 us, inside the twin's dead zone.
Mission GoalToTheLeft() {
  Mission m = BuiltinMission("obstacle-free");
  m.name = "goal-left";
  m.goal_m = {0.0, 1.0};
  return m;
}

TEST(StopReason, TwinDeadZoneIsTheBreakAwayPwmOfItsConfiguration) {
  // docs/twin.md: 16 % duty on the left, 19 % on the right (3234 / 3827 us measured on one
  // track alone; the stalled-motor formula gives the torque balance without the track load).
  const PwmCommand dz = TwinDeadZoneUs(LoadTwinParams(DefaultTwinParamsPath()));
  EXPECT_NEAR(dz.left_us, 3223.0, 5.0);
  EXPECT_NEAR(dz.right_us, 3804.0, 5.0);
}

TEST(StopReason, ThesisSmcWithTheGoalToItsLeftIsStuckInTheDeadZone) {
  const SimResult r = RunMission(GoalToTheLeft(), Twin("smc"));
  ASSERT_EQ(r.metrics.termination, Termination::kStuck);
  EXPECT_EQ(r.metrics.stop.cause, StopCause::kDeadZone);
  EXPECT_GE(r.metrics.stop.duration_s, 6.0);
  EXPECT_THAT(StopReasonText(r.metrics.stop),
              ::testing::StartsWith("commands inside the motors' dead zone (|PWM_L| < 3223 us, "
                                    "|PWM_R| < 3804 us) for 6.1 s"));
  // smc-robust turns in place instead and reaches it.
  EXPECT_TRUE(RunMission(GoalToTheLeft(), Twin("smc-robust")).metrics.success);
}

TEST(StopReason, TheMissionSettingReplacesThePlantsDeadBand) {
  Mission m = GoalToTheLeft();
  m.stuck.dead_zone_us = 1000.0;  // below the +-2000 us commanded: not a dead-zone stop
  const SimResult r = RunMission(m, Twin("smc"));
  ASSERT_EQ(r.metrics.termination, Termination::kStuck);
  EXPECT_EQ(r.metrics.stop.cause, StopCause::kNoProgress);
  EXPECT_THAT(StopReasonText(r.metrics.stop), ::testing::HasSubstr("no progress: 0.00 m"));
  const std::string path = ugv::test::TempPath("dead_zone.yaml");
  std::ofstream(path) << MissionToYaml(m);
  EXPECT_EQ(LoadMission(path).stuck.dead_zone_us, 1000.0);
}

TEST(StopReason, ASymmetricTrapIsBlockedByTheObstacle) {
  Mission m = BuiltinMission("obstacle-free");
  m.goal_m = {3.0, 0.0};
  m.obstacles = {{{1.5, 0.0}, 0.0}};
  m.apf.rho0_m = 1.0;
  m.navigation.planner = "none";  // the thesis's APF alone
  const SimResult r = RunMission(m, Twin("smc-robust"));
  ASSERT_EQ(r.metrics.termination, Termination::kStuck);
  EXPECT_EQ(r.metrics.stop.cause, StopCause::kBlocked);
  EXPECT_EQ(r.metrics.stop.obstacle, 0);
  EXPECT_THAT(StopReasonText(r.metrics.stop), ::testing::StartsWith("blocked by obstacles[0]"));
}

TEST(StopReason, ReversingTurnCommandsWithoutProgressAreOscillating) {
  const Mission m = BuiltinMission("obstacle-free");
  StopDiagnostics d;
  d.Restart(0.0);
  ControllerOutput c;
  c.pwm = {8000.0, 8000.0};  // outside any dead band
  for (int k = 0; k < 60; ++k) {
    c.omega_cmd = (k / 5) % 2 == 0 ? 0.5 : -0.5;  // 11 reversals
    d.Observe(0.01, c, {3000.0, 3000.0});
  }
  const StopReason r = d.Explain(m, 6.0, Pose2{}, {3000.0, 3000.0});
  EXPECT_EQ(r.cause, StopCause::kOscillating);
  EXPECT_EQ(r.reversals, 11);
  EXPECT_NEAR(r.travelled_m, 0.6, 1e-12);
  EXPECT_THAT(StopReasonText(r),
              ::testing::StartsWith("oscillating: the turn command reversed 11 times"));
  d.Restart(6.0);  // progress forgets it
  EXPECT_EQ(d.Explain(m, 6.1, Pose2{}, {3000.0, 3000.0}).cause, StopCause::kNoProgress);
}

}  // namespace
}  // namespace ugv
