#include "ugv/teleop/stick.h"

#include "ugv/control/manual_mix.h"

namespace ugv::teleop {

std::pair<double, double> StickToPwm(Stick s, double full_stick_pwm_us) {
  return MixManualStick(s.throttle / static_cast<double>(kStickMax),
                        s.steer / static_cast<double>(kStickMax), full_stick_pwm_us);
}

}  // namespace ugv::teleop
