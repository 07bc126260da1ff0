#pragma once
// Angle helpers. Convention (docs/conventions.md): angles in rad, wrapped to (-pi, pi].

#include <cmath>
#include <numbers>

namespace ugv {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Wraps an angle to (-pi, pi]. Non-finite input is returned unchanged (NaN stays NaN).
/// Within (-2pi, 2pi) (a difference of two wrapped angles) std::fmod would return the
/// angle itself and is skipped: the result is the same to the bit, at less cost.
inline double WrapAngle(double angle_rad) {
  double a = angle_rad;
  if (!(std::fabs(a) < kTwoPi)) {
    if (!std::isfinite(a)) return a;
    a = std::fmod(a, kTwoPi);  // (-2pi, 2pi)
  }
  if (a <= -kPi) a += kTwoPi;
  if (a > kPi) a -= kTwoPi;
  return a;
}

/// Smallest signed difference a - b, wrapped to (-pi, pi].
inline double AngleDiff(double a_rad, double b_rad) { return WrapAngle(a_rad - b_rad); }

inline constexpr double DegToRad(double deg) { return deg * std::numbers::pi / 180.0; }
inline constexpr double RadToDeg(double rad) { return rad * 180.0 / std::numbers::pi; }
inline constexpr double RpmToRadPerSec(double rpm) { return rpm * kTwoPi / 60.0; }

}  // namespace ugv
