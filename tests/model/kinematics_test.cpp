#include "ugv/model/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ugv {
namespace {

constexpr DiffDriveParams kGeom{0.025, 0.18};

TEST(DiffDrive, WheelsToTwistAndBackRoundTrips) {
  const WheelSpeeds w{3.0, 5.0};
  const BodyTwist t = WheelsToTwist(kGeom, w);
  EXPECT_NEAR(t.v_m_s, 0.025 * 4.0, 1e-15);
  EXPECT_NEAR(t.omega_rad_s, 0.025 * 2.0 / 0.18, 1e-15);
  const WheelSpeeds back = TwistToWheels(kGeom, t);
  EXPECT_NEAR(back.left_rad_s, 3.0, 1e-12);
  EXPECT_NEAR(back.right_rad_s, 5.0, 1e-12);
}

TEST(Unicycle, StraightLineAlongHeading) {
  const Pose2 q = IntegrateUnicycle({1.0, 2.0, kPi / 4}, {0.5, 0.0}, 2.0);
  EXPECT_NEAR(q.x_m, 1.0 + std::cos(kPi / 4), 1e-12);
  EXPECT_NEAR(q.y_m, 2.0 + std::sin(kPi / 4), 1e-12);
  EXPECT_NEAR(q.psi_rad, kPi / 4, 1e-15);
}

TEST(Unicycle, ExactOnACircleForConstantTwist) {
  // v = 0.2 m/s, omega = 0.5 rad/s: circle of radius 0.4 m centred at (0, 0.4).
  const BodyTwist t{0.2, 0.5};
  const double dt = 1.7;
  const Pose2 q = IntegrateUnicycle({}, t, dt);
  const double rad = t.v_m_s / t.omega_rad_s, ang = t.omega_rad_s * dt;
  EXPECT_NEAR(q.x_m, rad * std::sin(ang), 1e-14);
  EXPECT_NEAR(q.y_m, rad * (1.0 - std::cos(ang)), 1e-14);
  EXPECT_NEAR(q.psi_rad, ang, 1e-14);
}

TEST(Unicycle, OneBigStepEqualsManySmallSteps) {
  const BodyTwist t{0.15, -0.8};
  Pose2 fine;
  for (int i = 0; i < 1000; ++i) fine = IntegrateUnicycle(fine, t, 0.003);
  const Pose2 coarse = IntegrateUnicycle({}, t, 3.0);
  EXPECT_NEAR(fine.x_m, coarse.x_m, 1e-12);
  EXPECT_NEAR(fine.y_m, coarse.y_m, 1e-12);
  EXPECT_NEAR(fine.psi_rad, coarse.psi_rad, 1e-12);
}

TEST(Unicycle, TinyYawRateUsesTheSeriesWithoutLosingAccuracy) {
  const BodyTwist t{1.0, 1e-9};
  const Pose2 q = IntegrateUnicycle({}, t, 1.0);
  EXPECT_NEAR(q.x_m, 1.0, 1e-15);
  EXPECT_NEAR(q.y_m, 0.5e-9, 1e-20);
}

TEST(Odometry, TurnInPlaceKeepsPosition) {
  Odometry odo(kGeom);
  for (int i = 0; i < 10; ++i) odo.Update({-2.0, 2.0}, 0.1);
  EXPECT_NEAR(odo.pose().x_m, 0.0, 1e-15);
  EXPECT_NEAR(odo.pose().y_m, 0.0, 1e-15);
  EXPECT_NEAR(odo.pose().psi_rad, 0.025 * 4.0 / 0.18 * 1.0, 1e-12);
}

TEST(Odometry, HeadingStaysWrapped) {
  Odometry odo(kGeom);
  for (int i = 0; i < 200; ++i) odo.Update({-10.0, 10.0}, 0.1);
  EXPECT_GT(odo.pose().psi_rad, -kPi);
  EXPECT_LE(odo.pose().psi_rad, kPi);
}

}  // namespace
}  // namespace ugv
