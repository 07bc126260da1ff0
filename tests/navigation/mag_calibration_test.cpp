// Ellipse fit of the magnetometer calibration: recovers known hard/soft iron.

#include "ugv/navigation/mag_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <vector>

#include "ugv/core/angles.h"
#include "ugv/core/rng.h"

namespace ugv {
namespace {

struct Distortion {
  Eigen::Matrix2d soft;
  Eigen::Vector2d hard;
  double field_ut;
};

std::vector<Eigen::Vector2d> Rotation(const Distortion& d, double span_rad, int n, double noise_ut,
                                      std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector2d> s;
  for (int i = 0; i < n; ++i) {
    const double a = span_rad * i / n;
    const Eigen::Vector2d b(d.field_ut * std::cos(a), d.field_ut * std::sin(a));
    s.push_back(d.soft * b + d.hard + noise_ut * Eigen::Vector2d(rng.Normal(), rng.Normal()));
  }
  return s;
}

const Distortion kTwinLike{
    (Eigen::Matrix2d() << 1.10, 0.07, 0.07, 0.91).finished(), {11.0, -7.0}, 23.0};

TEST(MagCalibration, RecoversHardAndSoftIronWithoutNoise) {
  const auto s = Rotation(kTwinLike, 2 * std::numbers::pi, 200, 0.0, 1);
  const MagFitResult r = FitMagCalibration(s);
  ASSERT_TRUE(r.ok) << r.message.view();
  EXPECT_NEAR(r.calibration.hard_iron_ut.x(), 11.0, 1e-9);
  EXPECT_NEAR(r.calibration.hard_iron_ut.y(), -7.0, 1e-9);
  const Eigen::Matrix2d expected =
      kTwinLike.soft.inverse() * std::sqrt(kTwinLike.soft.determinant());
  EXPECT_LT((r.calibration.soft_iron_correction - expected).norm(), 1e-9);
  EXPECT_NEAR(r.calibration.field_ut, 23.0 * std::sqrt(kTwinLike.soft.determinant()), 1e-9);
  EXPECT_LT(r.rms_residual_ut, 1e-9);
}

TEST(MagCalibration, RecoversParametersUnderTwinNoise) {
  const auto s = Rotation(kTwinLike, 2 * std::numbers::pi, 400, 0.3, 2);
  const MagFitResult r = FitMagCalibration(s);
  ASSERT_TRUE(r.ok) << r.message.view();
  EXPECT_NEAR(r.calibration.hard_iron_ut.x(), 11.0, 0.1);
  EXPECT_NEAR(r.calibration.hard_iron_ut.y(), -7.0, 0.1);
  const Eigen::Matrix2d expected =
      kTwinLike.soft.inverse() * std::sqrt(kTwinLike.soft.determinant());
  EXPECT_LT((r.calibration.soft_iron_correction - expected).norm(), 0.01);
  EXPECT_NEAR(r.rms_residual_ut, 0.3, 0.1);
}

TEST(MagCalibration, CalibratedHeadingFollowsTheFieldDirection) {
  const auto s = Rotation(kTwinLike, 2 * std::numbers::pi, 400, 0.0, 3);
  const MagFitResult r = FitMagCalibration(s);
  ASSERT_TRUE(r.ok);
  double worst = 0.0;
  for (int i = 0; i < 36; ++i) {
    const double a = 0.17 * i;
    const Eigen::Vector2d raw =
        kTwinLike.soft * Eigen::Vector2d(std::cos(a), std::sin(a)) * 23.0 + kTwinLike.hard;
    worst = std::max(worst, std::abs(AngleDiff(r.calibration.HeadingRad(raw), -a)));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(MagCalibration, PartialRotationIsRefusedWithItsCoverage) {
  const auto s = Rotation(kTwinLike, std::numbers::pi, 200, 0.0, 4);
  const MagFitResult r = FitMagCalibration(s);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("covered only"), std::string::npos) << r.message.view();
}

TEST(MagCalibration, TooFewOrConstantSamplesAreRefused) {
  const std::vector<Eigen::Vector2d> few(5, Eigen::Vector2d(1, 2));
  EXPECT_FALSE(FitMagCalibration(few).ok);
  const std::vector<Eigen::Vector2d> still(50, Eigen::Vector2d(1, 2));
  const MagFitResult r = FitMagCalibration(still);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("no rotation"), std::string::npos);
}

}  // namespace
}  // namespace ugv
