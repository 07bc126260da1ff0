#include "ugv/core/angles.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ugv {
namespace {

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);   // +pi stays
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);  // -pi maps to +pi
  EXPECT_NEAR(WrapAngle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(7.0), 7.0 - kTwoPi, 1e-12);
  EXPECT_NEAR(WrapAngle(-100.0), -100.0 + 32 * kPi, 1e-12);
}

TEST(WrapAngle, NanStaysNan) { EXPECT_TRUE(std::isnan(WrapAngle(std::nan("")))); }

TEST(AngleDiff, TakesTheShortWayAcrossPi) {
  EXPECT_NEAR(AngleDiff(kPi - 0.1, -kPi + 0.1), -0.2, 1e-12);
  EXPECT_NEAR(AngleDiff(-kPi + 0.1, kPi - 0.1), 0.2, 1e-12);
}

TEST(Units, RpmConversion) { EXPECT_NEAR(RpmToRadPerSec(133.0), 13.927727, 1e-6); }

}  // namespace
}  // namespace ugv
