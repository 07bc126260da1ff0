#pragma once
// Grey-box structure `motor-speed`: a DC motor turning an inertial load
// against viscous and Coulomb friction, measured by a speed sensor with an
// offset (a tachogenerator's reading at rest, as on the DC motor benchmark,
// data/benchmarks/dc_motor_generator/):
//
//   dw/dt = a u - d w - c tanh(w / w_e)
//   y     = offset + w
//
// Parameters per unit inertia (only these ratios are identifiable from a
// voltage and a speed): a = K/J, d = b/J [1/s], c = F_c/J; w_e (fixed,
// 0.05 rad/s) the smoothing of sgn(w), whose slope at rest c / w_e is the
// stiff part (time constant w_e / c): the default sub-steps keep RK4 stable
// for c up to 2000 rad/s^2 (0.1 ms steps); a larger w_e allows fewer
// (--set friction_smoothing_rad_s=W --substeps M). Initial state from the
// data: w = y(0) - offset.

#include <memory>

#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

std::shared_ptr<const GreyboxStructure> MotorSpeedStructure();

}  // namespace ugv
