#pragma once
// Grey-box structure `devastator-tracks`: the Devastator's two DC motors,
// gearboxes, friction with a smooth stiction (the PWM dead zone) and the
// tracks on the ground, PWM -> wheel (sprocket) speeds, left and right
// parameters separate. The physics of the digital twin (docs/twin.md) with
// the simplifications an identification affords:
//
// Per side i = L, R (referred to the sprocket shaft):
//   H-bridge:  V_i = d_i (V_supply - V_bridge),  d_i = clamp(PWM_i / T_pwm, -1, 1)
//   armature:  i_i = (V_i - K_e w_i) / R            (quasi-static: L/R = 0.6 ms << Ts)
//   sprocket:  J_i dw_i/dt = eta_i K_e i_i - F_i r - tau_f,i(w_i)
//   friction:  tau_f = [tau_c + (tau_s - tau_c) exp(-|w|_e / w_s)] tanh(w / w_e) + b w
//   traction:  F_i = mu (m g / 2) tanh(sigma_i / v_0),
//              sigma_L = r w_L - (v - w_z B/2),  sigma_R = r w_R - (v + w_z B/2)
// Body:
//   m dv/dt     = F_L + F_R - c_rr m g tanh(v / v_0)
//   I_z dw_z/dt = (F_R - F_L) B/2 - M_turn tanh(w_z / w_0),   M_turn = mu_t m g l / 4
// States x = (w_L, w_R, v, w_z); outputs y = (w_L, w_R), averaged over the
// sample (the encoders' count difference over the period is the mean speed).
//
// Smooth stiction: the twin holds a sprocket stuck while the drive torque is
// below tau_s (a discontinuity); here sgn(w) is tanh(w / w_e) and |w| is
// sqrt(w^2 + w_e^2) - w_e, with the friction smoothing w_e (default
// 0.1 rad/s, below one encoder count per sample, 0.17 rad/s). A stuck sprocket
// then creeps at w = w_e atanh(T / tau_s) under a drive torque T < tau_s
// (< 0.15 rad/s up to T = 0.9 tau_s), and the friction's slope tau_s / w_e at
// standstill is the stiff part: time constant J w_e / tau_s (2.4 ms at the
// twin's values). RK4 needs h <~ 2.78 J w_e / tau_s, so the default sub-step is
// 4 ms (25 per 0.1 s sample); a larger w_e allows fewer sub-steps.
//
// Parameters are named as the twin's YAML keys (side suffix _left/_right).
// Free by default: per side gear_efficiency, inertia, coulomb_friction,
// stiction and viscous_friction, and the turning_resistance; their defaults
// are round starting values. Fixed by default at the Devastator's documented
// values (motor data sheet, measured geometry and mass, docs/twin.md): the
// supply, the motor constants R and K_e, the Stribeck speed, the body and the
// ground. `ugv identify --fix/--free/--set` changes any of them.

#include <memory>

#include "ugv/sysid/greybox/greybox.h"

namespace ugv {

std::shared_ptr<const GreyboxStructure> DevastatorTracksStructure();

}  // namespace ugv
