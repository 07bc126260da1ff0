#include "ugv/teleop/stick.h"

#include <cmath>

namespace ugv::teleop {

std::pair<double, double> StickToPwm(Stick s, double full_stick_pwm_us) {
  double f = s.throttle / static_cast<double>(kStickMax);
  double t = s.steer / static_cast<double>(kStickMax);
  const double norm = std::abs(f) + std::abs(t);
  if (norm > 1.0) {
    f /= norm;
    t /= norm;
  }
  return {full_stick_pwm_us * (f + t), full_stick_pwm_us * (f - t)};
}

}  // namespace ugv::teleop
