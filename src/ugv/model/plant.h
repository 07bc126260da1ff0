#pragma once
// The plant seen by a controller at its sample time: PWM in, wheel speeds out.
// Implemented by the digital twin (model/twin_plant.h), by identified models
// (sysid), and by anything else a simulator should drive.

#include <memory>
#include <string>

#include "ugv/model/kinematics.h"

namespace ugv {

struct PwmCommand {
  double left_us = 0.0;  ///< signed pulse width, -20000 ... 20000 (sign = direction)
  double right_us = 0.0;
};

/// A discrete-time plant u = (PWM_L, PWM_R) [µs] -> y = (omega_L, omega_R) [rad/s].
///
/// Step semantics (zero-order hold, as on the robot): the command is held for
/// one sample; Step returns the wheel speeds measured at the end of it. A
/// model with a direct (nk = 0) input term reads the held command as the
/// input at the new sample too, since no newer command exists at that instant.
class PlantModel {
 public:
  virtual ~PlantModel() = default;
  virtual double sample_time_s() const = 0;
  /// Back to rest: zero past inputs and outputs.
  virtual void Reset() = 0;
  virtual WheelSpeeds Step(const PwmCommand& u) = 0;
  /// A short description for reports ("twin", "narx wavenet 77/87 units", ...).
  virtual std::string Describe() const = 0;
};

}  // namespace ugv
