#pragma once
// Grey-box structure `motor-position`: a DC motor turning an inertial load
// against viscous, Coulomb and Stribeck friction, measured by a position
// sensor (the positioning benchmark, src/ugv/sim/positioning.h, is of this
// kind). The position is the integral of the speed, so the integrator is in
// the structure and the speed, not measured, is a hidden state:
//
//   dtheta/dt = w
//   dw/dt     = a u - d w - (c + (s - c) exp(-(w / w_s)^2)) tanh(w / w_e)
//   y         = theta
//
// Parameters per unit inertia (only these ratios are identifiable from a
// voltage and a position): a = K/J [rad/s^2/V], d = b/J [1/s], c = F_c/J and
// s = F_s/J [rad/s^2]; w_s the Stribeck speed, w_e (fixed, 0.05 rad/s) the
// smoothing of sgn(w). Initial state from the data: theta = y(0), w = 0 (at
// rest); with --initial-state fit both are estimated per experiment.

#include <memory>

#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

std::shared_ptr<const GreyboxStructure> MotorPositionStructure();

}  // namespace ugv
