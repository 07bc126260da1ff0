// Physics of the digital twin (SPEC §3): each test shows one property that the
// identification, the controllers or the calibration rely on.

#include "ugv/model/twin.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <set>

#include "ugv/core/error.h"

namespace ugv {
namespace {

TwinParams Defaults() { return LoadTwinParams(DefaultTwinParamsPath()); }

DevastatorTwin RunConstant(const TwinParams& p, double left_us, double right_us, double seconds,
                           std::uint64_t seed = 1) {
  DevastatorTwin twin(p, seed);
  for (int k = 0; k < static_cast<int>(seconds / 0.1); ++k) twin.Step(left_us, right_us, 0.1);
  return twin;
}

TEST(Twin, DefaultFileEqualsBuiltInDefaults) {
  // The YAML file documents the defaults; it must not drift from the code.
  EXPECT_EQ(TwinParamsToYaml(Defaults()), TwinParamsToYaml(TwinParams{}));
}

TEST(Twin, FullPwmNoLoadSpeedMatchesMotorRatingScaledBySupply) {
  TwinParams p = Defaults();
  p.wheels_lifted = true;
  const DevastatorTwin twin = RunConstant(p, 20000, 20000, 5.0);
  // Rating: 133 rpm at 6 V. Scaled to the voltage at the motor:
  const double v_motor = p.supply_voltage_v - p.bridge_drop_v;
  const double rated = RpmToRadPerSec(133.0) * v_motor / 6.0;
  // The drive's extra friction (track drag) lowers it by a computable amount:
  // steady state eta*Ke*i = tau_c + b*w and V = R i + Ke w.
  const TwinSideParams& s = p.left;
  const double kt = s.gear_efficiency * s.back_emf_v_s_rad;
  const double w_expected =
      (v_motor - s.resistance_ohm * s.coulomb_friction_n_m / kt) /
      (s.back_emf_v_s_rad + s.resistance_ohm * s.viscous_friction_n_m_s_rad / kt);
  EXPECT_NEAR(twin.truth().wheels.left_rad_s, w_expected, 0.01 * w_expected);
  EXPECT_NEAR(twin.truth().wheels.left_rad_s, rated, 0.15 * rated);
}

TEST(Twin, SmallPwmDoesNotMoveTheRobot) {
  const DevastatorTwin twin = RunConstant(Defaults(), 2500, 2500, 5.0);
  EXPECT_EQ(twin.truth().wheels.left_rad_s, 0.0);
  EXPECT_EQ(twin.truth().wheels.right_rad_s, 0.0);
  EXPECT_LT(twin.truth().pose.Position().Norm(), 1e-9);
  EXPECT_GT(twin.truth().current_left_a, 0.1);  // current flows, torque is below stiction
}

TEST(Twin, DeadZoneEndsNear16PercentDutyOnTheLeftAndLaterOnTheRight) {
  // docs/twin.md: stiction holds the sprockets up to about 16 % duty on the left and 19 %
  // on the right (the stiction torques scale with the supply voltage to keep it there).
  const DevastatorTwin below = RunConstant(Defaults(), 3100, 3100, 5.0);
  EXPECT_EQ(below.truth().wheels.left_rad_s, 0.0);
  EXPECT_EQ(below.truth().wheels.right_rad_s, 0.0);
  const DevastatorTwin between = RunConstant(Defaults(), 3400, 3400, 5.0);
  EXPECT_GT(between.truth().wheels.left_rad_s, 0.3);
  EXPECT_EQ(between.truth().wheels.right_rad_s, 0.0);
  const DevastatorTwin above = RunConstant(Defaults(), 4000, 4000, 5.0);
  EXPECT_GT(above.truth().wheels.right_rad_s, 0.3);
}

TEST(Twin, EqualPwmRightSideSlowerSoItCurvesRight) {
  const DevastatorTwin twin = RunConstant(Defaults(), 9000, 9000, 8.0);
  EXPECT_LT(twin.truth().wheels.right_rad_s, twin.truth().wheels.left_rad_s - 0.1);
  EXPECT_LT(twin.truth().pose.psi_rad, -0.1);  // clockwise
  EXPECT_LT(twin.truth().pose.y_m, -0.05);
}

TEST(Twin, SmcDutyCapGivesAboutThesisSpeed) {
  // SPEC §3: at the SMC's 45 % cap the robot moves at roughly 0.2 m/s, the speed of the
  // thesis's simulated "real" mission (1.41 m in about 7 s).
  const DevastatorTwin twin = RunConstant(Defaults(), 9000, 9000, 6.0);
  EXPECT_NEAR(twin.truth().twist.v_m_s, 0.20, 0.02);
}

TEST(Twin, EncoderQuantisationVisibleAtLowSpeed) {
  DevastatorTwin twin(Defaults(), 3);
  std::set<double> values;
  for (int k = 0; k < 100; ++k) {
    twin.Step(4200, 4200, 0.1);
    if (k > 30) values.insert(twin.sensors().encoder_speed.left_rad_s);
  }
  const double quantum = kTwoPi / twin.params().encoder_counts_per_rev / 0.1;
  ASSERT_GE(values.size(), 1u);
  EXPECT_LE(values.size(), 4u);  // a slow wheel reads only a few levels
  for (double v : values) EXPECT_NEAR(std::remainder(v, quantum), 0.0, 1e-9);
  EXPECT_GT(std::abs(*values.begin() - twin.truth().wheels.left_rad_s), 1e-6);
}

TEST(Twin, MagnetometerUncalibratedHeadingIsWrong) {
  TwinParams p = Defaults();
  p.mag_noise_ut = 0.0;
  DevastatorTwin twin(p, 5);
  double worst = 0.0;
  for (int k = 0; k < 80; ++k) {  // spin in place through all headings
    twin.Step(-14000, 14000, 0.1);
    worst = std::max(worst,
                     std::abs(AngleDiff(twin.UncalibratedMagHeading(), twin.truth().pose.psi_rad)));
  }
  EXPECT_GT(worst, DegToRad(20.0));
  // Without distortion the same reading is right.
  p.mag_hard_iron_ut = {0, 0, 0};
  p.mag_soft_iron = {1, 0, 0, 1};
  DevastatorTwin clean(p, 5);
  for (int k = 0; k < 80; ++k) {
    clean.Step(-14000, 14000, 0.1);
    EXPECT_NEAR(AngleDiff(clean.UncalibratedMagHeading(), clean.truth().pose.psi_rad), 0.0, 1e-9);
  }
}

TEST(Twin, GyroMeasuresYawRatePlusBias) {
  TwinParams p = Defaults();
  p.gyro_noise_rad_s = 0.0;
  p.gyro_bias_walk_rad_s2 = 0.0;
  DevastatorTwin twin(p, 9);
  for (int k = 0; k < 30; ++k) twin.Step(6000, 12000, 0.1);
  EXPECT_NEAR(twin.sensors().gyro_rad_s.z(), twin.truth().twist.omega_rad_s + p.gyro_bias_rad_s,
              1e-12);
}

TEST(Twin, DeterministicForASeedAndDifferentAcrossSeeds) {
  auto run = [](std::uint64_t seed) {
    DevastatorTwin twin(TwinParams{}, seed);
    double acc = 0.0;
    for (int k = 0; k < 50; ++k) {
      twin.Step(8000, 7000, 0.1);
      acc += twin.sensors().gyro_rad_s.z() + twin.sensors().mag_ut.x();
    }
    return acc;
  };
  EXPECT_EQ(run(42), run(42));
  EXPECT_NE(run(42), run(43));
}

TEST(Twin, StepSizeDoesNotChangeThePhysics) {
  // Ten 10 ms steps and one 100 ms step integrate the same substeps.
  DevastatorTwin a(TwinParams{}, 1), b(TwinParams{}, 1);
  for (int k = 0; k < 20; ++k) {
    a.Step(10000, 6000, 0.1);
    for (int j = 0; j < 10; ++j) b.Step(10000, 6000, 0.01);
  }
  EXPECT_NEAR(a.truth().pose.x_m, b.truth().pose.x_m, 1e-9);
  EXPECT_NEAR(a.truth().pose.psi_rad, b.truth().pose.psi_rad, 1e-9);
  EXPECT_EQ(a.sensors().encoder_left_counts, b.sensors().encoder_left_counts);
}

TEST(Twin, NonFiniteCommandIsTreatedAsStop) {
  DevastatorTwin twin(TwinParams{}, 1);
  twin.Step(std::nan(""), INFINITY, 0.5);
  EXPECT_EQ(twin.truth().wheels.left_rad_s, 0.0);
  EXPECT_EQ(twin.truth().wheels.right_rad_s, 0.0);
}

class TwinFile : public ::testing::Test {
 protected:
  std::string Write(const std::string& text) {
    // ctest runs these tests as parallel processes: one file per test and process.
    path_ = ::testing::TempDir() + "/twin_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
            std::to_string(getpid()) + ".yaml";
    std::ofstream(path_) << text;
    return path_;
  }
  std::string path_;
};

TEST_F(TwinFile, UnknownKeyIsAnErrorNamingIt) {
  try {
    LoadTwinParams(Write("power:\n  supply_voltage_v: 7.4\n  supply_volts: 8\n"));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("supply_volts"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
}

TEST_F(TwinFile, OutOfRangeValueIsAnError) {
  EXPECT_THROW(LoadTwinParams(Write("left:\n  gear_efficiency: 1.5\n")), InputError);
  EXPECT_THROW(LoadTwinParams(Write("left:\n  resistance_ohm: abc\n")), InputError);
}

TEST_F(TwinFile, PartialFileKeepsOtherDefaults) {
  const TwinParams p = LoadTwinParams(Write("power:\n  supply_voltage_v: 6.0\n"));
  EXPECT_EQ(p.supply_voltage_v, 6.0);
  EXPECT_EQ(p.left.resistance_ohm, TwinParams{}.left.resistance_ohm);
}

TEST_F(TwinFile, WrittenParametersReadBackIdentically) {
  TwinParams p;
  p.right.gear_efficiency = 0.4123456789;
  p.encoder_counts_per_rev = 1024;
  const TwinParams q = LoadTwinParams(Write(TwinParamsToYaml(p)));
  EXPECT_EQ(TwinParamsToYaml(p), TwinParamsToYaml(q));
}

}  // namespace
}  // namespace ugv
