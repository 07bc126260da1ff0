#pragma once
// Grey-box structure `cascaded-tanks`: the physical model of the Cascaded
// Tanks benchmark (Schoukens, Mattsson, Wigren, Noel 2016; data in
// data/benchmarks/cascaded_tanks/). A pump (u, V) fills the upper tank, which
// drains through a small opening into the lower one, which drains freely;
// levels in volts of the lower tank's level sensor. Torricelli outflow
// q = k sqrt(h), and the upper tank overflows at level h1, a fraction k5 of
// the spill reaching the lower tank, which itself overflows at h2:
//
//   dx1/dt = (1 - s1) k4 u - k1 sqrt(x1)
//   dx2/dt = (1 - s2) (k2 sqrt(x1) + k5 s1 k4 u) - k3 sqrt(x2)
//   y      = offset + x2 + b2 x2^2 + b3 x2^3
//
// with the overflow switches smoothed over e (a fixed parameter, 0.05 V):
// s_j = (1 + tanh((x_j - h_j) / e)) / 2, and sqrt(x) of the smoothed positive
// part max(x, 0) (greybox.h SmoothPositive, over 1e-3 V) so that an empty tank
// stays differentiable. The sensor's calibration is a cubic with unit slope
// at the empty tank (the benchmark's capacitive sensors are not calibrated;
// the unit slope fixes the lower level's scale); b2 = b3 = 0 is a linear
// sensor. Optional (fixed by default): a pump threshold u0 (0), the pump
// delivering k4 max(u - u0, 0), and outflow exponents a1, a2 (Torricelli's
// 1/2), the outflows k1 x1^a1 and k3 x2^a2. States x = (upper, lower level);
// initial state from the data: x2 the level the sensor reads as y(0), x1 at
// the lower tank's equilibrium k2 x1^a1 = k3 x2^a2 (or fitted per
// experiment: --initial-state fit).

#include <memory>

#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

std::shared_ptr<const GreyboxStructure> CascadedTanksStructure();

}  // namespace ugv
