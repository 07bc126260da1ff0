#pragma once
// Sliding-mode tracking of a virtual vehicle, with turn-in-place, dead-zone
// compensation and track-speed regulation: the controller "smc-robust"
// (docs/simulation.md, "smc-robust").
//
// Outer loop: the sliding-mode law of thesis eq. 4.2-4.4, in physical units,
// applied to a real tracking error. A virtual vehicle p_v = (x_v, y_v) is the
// controller's state: it integrates the APF references ahead of the robot,
//   p_v(k+1) = p_v(k) + Ts v_r(k) [cos psi_d(k), sin psi_d(k)],   v_r = min(c_v V_d, v_max),
// and is never re-anchored on the robot while tracking, so x_e, y_e are the
// robot's lag and offset and the surfaces can reach zero. Its lead is bounded,
// |p_v(k+1) - p_r(k)| <= L_max (it is pulled back towards the robot), so it
// cannot run away from a robot that cannot follow.
// Errors in the robot frame:
//   [x_e, y_e] = R(psi_r)^T (p_v - p_r),   psi_e = wrap(psi_d - psi_r)
// Surfaces (eq. 4.2, with a lateral gain k_y; k_y = 1 is the thesis's surface):
//   s1 = x_e,   s2 = psi_e + atan(k_y v_r y_e)
// Reaching law (eq. 4.3): s_i' = -q_i s_i - p_i s_i / (|s_i| + eps_i), which eq. 4.4
// enforces for the unicycle error dynamics
//   x_e' = omega y_e - v + v_r cos psi_e,  y_e' = -omega x_e + v_r sin psi_e,  psi_e' = omega_d -
//   omega: v_c     = q1 s1 + p1 s1 / (|s1| + eps1) + omega_r y_e + v_r cos(psi_e) omega_c = [q2 s2
//   + p2 s2 / (|s2| + eps2) + omega_d + k_y (y_e v_r' + v_r^2 sin psi_e) / D]
//             / (1 + k_y x_e v_r / D),                      D = 1 + (k_y v_r y_e)^2,
// omega_d = wrap(psi_d(k) - psi_d(k-1)) / Ts clamped to +-omega_max, v_r' likewise
// by difference; the denominator is kept >= min_denominator. v_c in [v_min, v_max],
// omega_c in [-omega_max, omega_max] [m/s, rad/s].
//
// Large heading errors (|wrap(psi_d - psi_r)| > turn_enter_rad, until it falls below
// turn_exit_rad): turn in place, v_c = 0, omega_c = clamp(k_turn psi_e, +-turn_rate_max),
// with the virtual vehicle held on the robot (tracking restarts from zero error).
//
// Inner loop, per track i (L: sign -1, R: +1), from the commanded and measured body twist
// (v_i* = v_c +- omega_c B/2, v_i = v_r +- omega_r B/2):
//   u_i = v_i* / c_d + k_p (v_i* - v_i) + I_i,   I_i(k+1) = clamp(I_i + k_i (v_i* - v_i) Ts,
//   +-I_max) PWM_i = T_pwm [u_i + sgn(v_i*) d_z min(1, |v_i*| / v_blend)],   |PWM_i| <= duty_max
//   T_pwm
// c_d: track speed per unit duty above the dead zone, d_z = dead_zone_us / T_pwm the
// dead-zone compensation (a configured value; pass an identified or grey-box estimate as
// the setting dead_zone_us). The integral is frozen while the PWM is clipped in the
// direction the error pushes (anti-windup). A differential command from rest therefore
// starts at the dead zone's edge on both tracks, and the integral raises it until the
// tracks break away whatever the actual stiction.
//
// Every step is allocation-free and a pure function of (params, state, input).

#include "ugv/control/controller.h"

namespace ugv {

/// Names, units, defaults, ranges and tuning bounds of these are those of the parameter
/// table (SmcRobustParameterTable, smc_robust.cpp; `ugv tune --help` prints it).
struct SmcRobustParams {
  SmcRobustParams();  ///< the table's defaults at Ts = 0.1 s
  // Sliding mode (eq. 4.4).
  double q1, p1, eps1, q2, p2, eps2;
  double k_y;              ///< lateral gain of s2
  double min_denominator;  ///< guard on 1 + k_y x_e v_r / D
  // Reference (virtual vehicle).
  double v_ref_scale;      ///< c_v: reference speed per unit of the APF's V_d
  double v_min_m_s;        ///< lower bound of v_c
  double v_max_m_s;        ///< upper bound of v_r and v_c
  double omega_max_rad_s;  ///< |omega_c| and |omega_d| bound
  double lead_max_m;       ///< L_max, how far the virtual vehicle may lead
  // Turn in place.
  double turn_enter_rad, turn_exit_rad, turn_gain, turn_rate_max_rad_s;
  // Actuator model and track-speed loop.
  double track_width_m;                           ///< B of the odometry
  double speed_per_duty_m_s;                      ///< c_d
  double dead_zone_us;                            ///< dead-zone compensation
  double dead_zone_blend_m_s;                     ///< v_blend
  double track_kp, track_ki, track_integral_max;  ///< k_p, k_i, I_max
  double duty_max;                                ///< PWM limit as a duty
  double pwm_period_us;                           ///< T_pwm
  double sample_time_s;                           ///< Ts
};

const BoundParameterTable<SmcRobustParams>& SmcRobustParameterTable();

struct SmcRobustState {
  double x_v_m = 0.0, y_v_m = 0.0;  ///< virtual vehicle position (valid when anchored)
  bool anchored = false;            ///< false: the next step places it on the robot
  bool turning = false;             ///< turning in place
  double psi_ref_prev_rad = 0.0;    ///< psi_d(k-1) (valid when anchored)
  double v_ref_prev_m_s = 0.0;      ///< v_r(k-1) (valid when anchored)
  double integral_left = 0.0, integral_right = 0.0;  ///< I_L, I_R [duty]
};

/// One controller step: a pure function. Writes the state for the next step to *next.
ControllerOutput SmcRobustStep(const SmcRobustParams& p, const SmcRobustState& state,
                               const ControllerInput& in, SmcRobustState* next);

/// The registry entry (controller.h) "smc-robust".
ControllerEntry SmcRobustControllerEntry();

class SmcRobustController final : public Controller {
 public:
  explicit SmcRobustController(SmcRobustParams params);
  std::string Name() const override { return "smc-robust"; }
  void Configure(const ControllerSettings& settings) override;
  ControllerSettings Settings() const override;
  void Reset() override { state_ = SmcRobustState{}; }
  ControllerOutput Compute(const ControllerInput& in) override {
    SmcRobustState next;
    const ControllerOutput out = SmcRobustStep(params_, state_, in, &next);
    state_ = next;
    return out;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<SmcRobustController>(*this);
  }
  const SmcRobustParams& params() const { return params_; }
  const SmcRobustState& state() const { return state_; }

 private:
  SmcRobustParams params_;
  SmcRobustState state_;
};

}  // namespace ugv
