#pragma once
// The actuation task's rule (docs/firmware.md, "Threads"): which PWM the tracks
// get in a period, from the state, the arming and the latest commands. Pure: the
// task (Firmware::ActuationStep) adds the link-loss failsafe, writes the PWM and
// shares what it wrote.

#include "ugv/firmware/fsm.h"
#include "ugv/firmware/global_data.h"

namespace ugv::firmware {

/// The PWM magnitudes the mixing uses [µs] (FirmwareOptions).
struct PwmLimits {
  double max_pwm_us = 20000.0;          ///< |PWM| clamp of every output
  double manual_max_pwm_us = 12000.0;   ///< full stick in manual mode
  double calibration_pwm_us = 14000.0;  ///< the turn in place of a calibration run
};

struct PwmOutput {
  double left_us = 0.0, right_us = 0.0;
};

/// The PWM of one period: armed in SYS_RUN_AUTO the auto command; armed in
/// SYS_RUN_MANUAL the stick mixed to tracks (forward + yaw, scaled down to a sum of
/// magnitudes of at most 1); a collecting calibration run (`calibrating`) turns in
/// place counter-clockwise; otherwise 0. A non-finite result is 0 on both sides;
/// each side is clamped to max_pwm_us.
PwmOutput MixPwm(const CommandData& c, FsmState state, bool armed, bool calibrating,
                 const PwmLimits& limits);

}  // namespace ugv::firmware
