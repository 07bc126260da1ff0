// The navigation estimate of the simulator (sim/navigation_estimate.h): the EKF with the
// planner, odometry without, the `estimate:` key, the synthetic gyro and magnetometer, and
// the heading kept through turns in place.

#include "ugv/sim/navigation_estimate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "test_temp.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/random_obstacles.h"
#include "ugv/sim/simulator.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;

SimOptions On(const std::string& plant, const std::string& controller) {
  SimOptions o;
  o.controller = controller;
  o.plant = plant == "twin" ? ResolvePlantSpec("twin") : DefaultPlantSpec();
  return o;
}

double MaxHeadingError(const SimResult& r) {
  double e = 0.0;
  for (const SimSample& s : r.trace)
    e = std::max(e, std::fabs(AngleDiff(s.nav.psi_rad, s.truth.psi_rad)));
  return e;
}

TEST(NavigationEstimate, TheEkfRunsWithThePlannerAndOdometryWithout) {
  Mission m = BuiltinMission("obstacles");
  m.navigation.planner = "none";
  EXPECT_EQ(MissionEstimate(m), EstimateKind::kOdometry);
  m.navigation.planner = "grid";
  EXPECT_EQ(MissionEstimate(m), EstimateKind::kEkf);
  m.navigation.estimate = "odometry";
  EXPECT_EQ(MissionEstimate(m), EstimateKind::kOdometry);
  m.navigation.planner = "none";
  m.navigation.estimate = "ekf";
  EXPECT_EQ(MissionEstimate(m), EstimateKind::kEkf);
  m.navigation.estimate = "gps";
  EXPECT_THROW(ValidateMission(m, "m"), InputError);
}

TEST(NavigationEstimate, MissionFilesTakeTheEstimateKeyWithItsLine) {
  const std::string dir = test::TempDirOfThisProcess();
  std::ofstream(dir + "/e.yaml") << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\n"
                                    "navigation: {estimate: ekf}\n";
  const Mission m = LoadMission(dir + "/e.yaml");
  EXPECT_EQ(m.navigation.estimate, "ekf");
  EXPECT_THAT(MissionToYaml(m), HasSubstr("estimate: ekf"));
  std::ofstream(dir + "/bad.yaml")
      << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\n"
         "navigation:\n  estimate: gps\n";
  try {
    LoadMission(dir + "/bad.yaml");
    ADD_FAILURE() << "estimate: gps accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("(line 5): estimate 'gps' is not one of odometry, ekf"));
  }
}

// The synthetic gyro is the true mean rate plus the twin's bias and noise, the heading the
// true one plus the twin's magnetometer noise on its field (0.3 / 23 = 0.013 rad).
TEST(NavigationEstimate, SyntheticAttitudeHasTheTwinsBiasAndNoise) {
  const TwinParams& tp = SimSensorTwinParams();
  SyntheticAttitude a(tp, 42);
  const int n = 20000;
  double gyro_sum = 0.0, heading_sum = 0.0, heading_sq = 0.0;
  for (int k = 0; k < n; ++k) {
    const double psi0 = 0.01 * k, psi1 = psi0 + 0.05;  // 0.5 rad/s over 0.1 s
    const AttitudeSample s = a.Sample(psi0, psi1, 0.1);
    gyro_sum += s.gyro_rad_s - 0.5;
    const double e = AngleDiff(s.heading_rad, psi1);
    heading_sum += e;
    heading_sq += e * e;
  }
  // The bias walks by 2e-4 rad/s/sqrt(s): over 2000 s at most a few 1e-3 rad/s.
  EXPECT_NEAR(gyro_sum / n, tp.gyro_bias_rad_s, 0.01);
  EXPECT_NEAR(heading_sum / n, 0.0, 5e-4);  // 4 sigma of the mean
  EXPECT_NEAR(std::sqrt(heading_sq / n), tp.mag_noise_ut / tp.mag_horizontal_ut, 5e-4);
  // Seeded: the same seed gives the same samples.
  SyntheticAttitude b(tp, 42), c(tp, 42);
  EXPECT_EQ(b.Sample(0.0, 0.1, 0.1).gyro_rad_s, c.Sample(0.0, 0.1, 0.1).gyro_rad_s);
}

// The twin's magnetometer through the exact inverse of its hard and soft iron gives its
// heading within the noise.
TEST(NavigationEstimate, TheTwinsCalibratedHeadingIsItsTrueHeading) {
  DevastatorTwin twin(SimSensorTwinParams(), 3);
  twin.Reset({0.0, 0.0, 2.5});
  double worst = 0.0;
  for (int k = 0; k < 60; ++k) {
    twin.Step(-9000.0, 9000.0, 0.1);  // turning in place through every heading
    worst = std::max(
        worst, std::fabs(AngleDiff(TwinAttitude(twin).heading_rad, twin.truth().pose.psi_rad)));
  }
  EXPECT_LT(worst, 0.06);  // 4.5 sigma of 0.013 rad
}

// Field 1-142 starts facing away from its goal: a turn in place, then a straight run. The
// encoders and gyro correct the rates before the pose is predicted, so the heading does not
// lag by (omega_k - omega_k-1) Ts when the turn ends (predicting first left it 0.08 rad off,
// the magnetometer gated out, and the robot touched an obstacle).
TEST(NavigationEstimate, TheEkfHeadingFollowsATurnInPlace) {
  Mission m = RandomObstacleField(1, 142).mission;
  m.navigation.planner = "grid";
  for (const std::string plant : {"narx", "twin"}) {
    const SimResult r = RunMission(m, On(plant, "pid"));
    EXPECT_EQ(r.metrics.termination, Termination::kGoal) << plant;
    EXPECT_LT(MaxHeadingError(r), 0.04) << plant;
    EXPECT_LT(r.metrics.final_distance_m, 0.2) << plant;
  }
}

// On the twin, odometry with the nominal geometry overstates the yaw of every turn (track
// slip): with it some of these fields end in a collision; with the EKF all are reached.
TEST(NavigationEstimate, RandomFieldsOnTheTwinAreReachedOnTheEkf) {
  const std::vector<Mission> set = RandomObstacleMissions(16, 1);
  for (const std::string controller : {"pid", "smc-robust"}) {
    int reached = 0, odometry_collisions = 0;
    for (Mission m : set) {
      m.navigation.planner = "grid";
      const SimResult r = RunMission(m, On("twin", controller));
      EXPECT_EQ(r.metrics.termination, Termination::kGoal) << m.name << " " << controller;
      EXPECT_GT(r.metrics.min_clearance_m, m.collision_radius_m) << m.name << " " << controller;
      reached += r.metrics.success;
      m.navigation.estimate = "odometry";
      odometry_collisions +=
          RunMission(m, On("twin", controller)).metrics.termination == Termination::kCollision;
    }
    EXPECT_EQ(reached, 16) << controller;
    EXPECT_GE(odometry_collisions, 1) << controller;
  }
}

// A turn-rate step from rest that the filter does not expect (a recovery's spin at 6 rad/s):
// the gates reject the gyro and then the magnetometer; the lock-out handling reopens them,
// so the heading comes back to the truth instead of staying off for good.
TEST(NavigationEstimate, AGateLockOutAfterASpinIsUndone) {
  const DiffDriveParams geometry{0.025, 0.18};
  NavigationEstimate e(EstimateKind::kEkf, geometry, SimEkfParams(geometry), {});
  SyntheticAttitude imu(SimSensorTwinParams(), 11);
  Pose2 truth;
  const BodyTwist spin{0.0, 6.0};
  for (int k = 0; k < 30; ++k) {  // 3 s of spinning in place
    const Pose2 next = IntegrateUnicycle(truth, spin, 0.1);
    e.Update(TwistToWheels(geometry, spin), imu.Sample(truth.psi_rad, next.psi_rad, 0.1), 0.1);
    truth = next;
  }
  EXPECT_GE(e.gyro_resets() + e.heading_resets(), 1);
  EXPECT_LT(std::fabs(AngleDiff(e.pose().psi_rad, truth.psi_rad)), 0.05);
}

}  // namespace
}  // namespace ugv
