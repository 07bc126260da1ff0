#include "ugv/firmware/actuation.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "ugv/control/manual_mix.h"

namespace ugv::firmware {

PwmOutput MixPwm(const CommandData& c, FsmState state, bool armed, bool calibrating,
                 const PwmLimits& limits) {
  double left = 0.0, right = 0.0;
  if (armed && state == FsmState::kRunAuto) {
    left = c.auto_pwm_left_us;
    right = c.auto_pwm_right_us;
  } else if (armed && state == FsmState::kRunManual) {
    std::tie(left, right) =
        MixManualStick(c.manual_forward, c.manual_yaw, limits.manual_max_pwm_us);
  } else if (state == FsmState::kCalibrating && calibrating) {
    // Rotate in place, counter-clockwise.
    left = -limits.calibration_pwm_us;
    right = limits.calibration_pwm_us;
  }
  if (!std::isfinite(left) || !std::isfinite(right)) left = right = 0.0;
  left = std::clamp(left, -limits.max_pwm_us, limits.max_pwm_us);
  right = std::clamp(right, -limits.max_pwm_us, limits.max_pwm_us);
  return {left, right};
}

}  // namespace ugv::firmware
