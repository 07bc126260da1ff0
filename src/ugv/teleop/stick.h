#pragma once
// The stick of manual driving: what MAVLink MANUAL_CONTROL carries to the
// firmware's SYS_RUN_MANUAL (docs/firmware.md, "Manual driving with ugv teleop").

#include <utility>

namespace ugv::teleop {

/// x forward (throttle) and r yaw (steer, positive = right), both in -1000..1000.
struct Stick {
  int throttle = 0;
  int steer = 0;
  bool operator==(const Stick&) const = default;
};

inline constexpr int kStickMax = 1000;

/// Full stick in the firmware's SYS_RUN_MANUAL (its manual_max_pwm_us default).
inline constexpr double kManualFullStickPwmUs = 12000.0;

/// The firmware's manual mixing (ugv/control/manual_mix.h, docs/firmware.md):
/// PWM_L = F (x + r) / 1000, PWM_R = F (x - r) / 1000 with F = full_stick_pwm_us,
/// (x, r) scaled down together when |x| + |r| > 1000. Returns (left, right) in µs.
std::pair<double, double> StickToPwm(Stick s, double full_stick_pwm_us = kManualFullStickPwmUs);

}  // namespace ugv::teleop
