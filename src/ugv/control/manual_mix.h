#pragma once
// The manual mixing of SYS_RUN_MANUAL (docs/firmware.md, MANUAL_CONTROL row): the one law
// the firmware applies and the teleop side predicts. Header-only: the Cortex-M4F image
// compiles it too.

#include <cmath>
#include <utility>

namespace ugv {

/// (left, right) PWM in µs for forward f and yaw t (positive = right) in [-1, 1]:
/// full_pwm_us (f + t, f - t), with (f, t) scaled down together when |f| + |t| > 1.
inline std::pair<double, double> MixManualStick(double forward, double yaw, double full_pwm_us) {
  const double norm = std::abs(forward) + std::abs(yaw);
  if (norm > 1.0) {
    forward /= norm;
    yaw /= norm;
  }
  return {full_pwm_us * (forward + yaw), full_pwm_us * (forward - yaw)};
}

}  // namespace ugv
