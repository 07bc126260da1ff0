// The PWM rule of an actuation period (actuation.h).

#include "ugv/firmware/actuation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ugv::firmware {
namespace {

using S = FsmState;

const PwmLimits kLimits{20000.0, 12000.0, 14000.0};

CommandData Auto(double left, double right) {
  CommandData c;
  c.auto_pwm_left_us = left;
  c.auto_pwm_right_us = right;
  return c;
}

CommandData Stick(double forward, double yaw) {
  CommandData c;
  c.manual_forward = forward;
  c.manual_yaw = yaw;
  return c;
}

TEST(MixPwm, ArmedInAutoTheAutoCommandDrives) {
  const PwmOutput p = MixPwm(Auto(5000, -3000), S::kRunAuto, true, false, kLimits);
  EXPECT_EQ(p.left_us, 5000);
  EXPECT_EQ(p.right_us, -3000);
}

TEST(MixPwm, DisarmedOrInAnotherStateTheMotorsStand) {
  EXPECT_EQ(MixPwm(Auto(5000, 5000), S::kRunAuto, false, false, kLimits).left_us, 0);
  EXPECT_EQ(MixPwm(Auto(5000, 5000), S::kSafe, true, false, kLimits).left_us, 0);
  EXPECT_EQ(MixPwm(Stick(1, 0), S::kRunAuto, true, false, kLimits).left_us, 0);
  EXPECT_EQ(MixPwm(Auto(5000, 5000), S::kFailsafeLink, true, true, kLimits).right_us, 0);
}

TEST(MixPwm, ManualMixesForwardAndYawIntoTracks) {
  const PwmOutput p = MixPwm(Stick(0.5, 0.25), S::kRunManual, true, false, kLimits);
  EXPECT_EQ(p.left_us, 12000 * 0.75);
  EXPECT_EQ(p.right_us, 12000 * 0.25);
  // Full stick forward and full yaw: scaled to a sum of magnitudes of 1.
  const PwmOutput q = MixPwm(Stick(1.0, -1.0), S::kRunManual, true, false, kLimits);
  EXPECT_EQ(q.left_us, 0.0);
  EXPECT_EQ(q.right_us, 12000.0);
  EXPECT_EQ(MixPwm(Stick(1, 0), S::kRunManual, false, false, kLimits).left_us, 0);
}

TEST(MixPwm, ACollectingCalibrationTurnsInPlaceCounterClockwise) {
  const PwmOutput p = MixPwm(CommandData{}, S::kCalibrating, false, true, kLimits);
  EXPECT_EQ(p.left_us, -14000);
  EXPECT_EQ(p.right_us, 14000);
  // The run over (fitting): no more turning.
  EXPECT_EQ(MixPwm(CommandData{}, S::kCalibrating, false, false, kLimits).left_us, 0);
}

TEST(MixPwm, OutputsAreClampedAndANonFiniteCommandStops) {
  const PwmOutput p = MixPwm(Auto(90000, -90000), S::kRunAuto, true, false, kLimits);
  EXPECT_EQ(p.left_us, 20000);
  EXPECT_EQ(p.right_us, -20000);
  const PwmOutput q = MixPwm(Auto(NAN, 3000), S::kRunAuto, true, false, kLimits);
  EXPECT_EQ(q.left_us, 0);
  EXPECT_EQ(q.right_us, 0);
  const PwmOutput r = MixPwm(Stick(INFINITY, 0), S::kRunManual, true, false, kLimits);
  EXPECT_EQ(r.left_us, 0);
  EXPECT_EQ(r.right_us, 0);
}

TEST(PromoteDueCommand, APendingCommandBecomesTheAutoCommandAtItsTime) {
  CommandData c = Auto(1, 2);
  c.pending_pwm_left_us = 300;
  c.pending_pwm_right_us = 400;
  c.pending_at_us = 5000;
  PromoteDueCommand(c, 4999);
  EXPECT_EQ(c.auto_pwm_left_us, 1);
  EXPECT_EQ(c.pending_at_us, 5000);
  PromoteDueCommand(c, 5000);
  EXPECT_EQ(c.auto_pwm_left_us, 300);
  EXPECT_EQ(c.auto_pwm_right_us, 400);
  EXPECT_EQ(c.auto_time_us, 5000);
  EXPECT_EQ(c.pending_at_us, 0);
  PromoteDueCommand(c, 9000);  // none pending: unchanged
  EXPECT_EQ(c.auto_time_us, 5000);
}

}  // namespace
}  // namespace ugv::firmware
