#include "ugv/control/smc_robust.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

std::array<detail::SettingField, 27> Fields(SmcRobustParams& p) {
  return {{{"q1", &p.q1},
           {"p1", &p.p1},
           {"eps1", &p.eps1},
           {"q2", &p.q2},
           {"p2", &p.p2},
           {"eps2", &p.eps2},
           {"k_y", &p.k_y},
           {"min_denominator", &p.min_denominator},
           {"v_ref_scale", &p.v_ref_scale},
           {"v_min_m_s", &p.v_min_m_s},
           {"v_max_m_s", &p.v_max_m_s},
           {"omega_max_rad_s", &p.omega_max_rad_s},
           {"lead_max_m", &p.lead_max_m},
           {"turn_enter_rad", &p.turn_enter_rad},
           {"turn_exit_rad", &p.turn_exit_rad},
           {"turn_gain", &p.turn_gain},
           {"turn_rate_max_rad_s", &p.turn_rate_max_rad_s},
           {"track_width_m", &p.track_width_m},
           {"speed_per_duty_m_s", &p.speed_per_duty_m_s},
           {"dead_zone_us", &p.dead_zone_us},
           {"dead_zone_blend_m_s", &p.dead_zone_blend_m_s},
           {"track_kp", &p.track_kp},
           {"track_ki", &p.track_ki},
           {"track_integral_max", &p.track_integral_max},
           {"duty_max", &p.duty_max},
           {"pwm_period_us", &p.pwm_period_us},
           {"sample_time_s", &p.sample_time_s}}};
}

void Check(bool ok, const char* name, double v, const char* range) {
  if (!ok) throw InputError(fmt::format("smc-robust: {} = {} is out of range ({})", name, v, range));
}

double Sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

struct TrackCommand {
  double duty = 0.0;
  bool clipped = false;
};

// The track-speed loop of one side (header: inner loop); writes the next integral.
TrackCommand TrackStep(const SmcRobustParams& p, double target_m_s, double measured_m_s,
                       double integral, double* next_integral) {
  const double error = target_m_s - measured_m_s;
  const double direction = Sign(target_m_s);
  const double dead_zone = direction * (p.dead_zone_us / p.pwm_period_us) *
                           std::min(1.0, std::fabs(target_m_s) / p.dead_zone_blend_m_s);
  const double raw = target_m_s / p.speed_per_duty_m_s + p.track_kp * error +
                     direction * integral + dead_zone;
  TrackCommand c;
  c.duty = std::clamp(raw, -p.duty_max, p.duty_max);
  c.clipped = c.duty != raw;
  // The integral is a magnitude in the direction of motion (friction and gain deficits
  // do not change sign with it); frozen while clipping in the direction it would push.
  const double step = direction * p.track_ki * error * p.sample_time_s;
  const bool deepens = c.clipped && direction * step > 0.0 && Sign(raw) == direction;
  *next_integral =
      deepens ? integral
              : std::clamp(integral + step, -p.track_integral_max, p.track_integral_max);
  return c;
}

}  // namespace

void ValidateSmcRobustParams(const SmcRobustParams& p) {
  Check(p.q1 > 0, "q1", p.q1, "> 0");
  Check(p.p1 > 0, "p1", p.p1, "> 0");
  Check(p.eps1 > 0, "eps1", p.eps1, "> 0");
  Check(p.q2 > 0, "q2", p.q2, "> 0");
  Check(p.p2 > 0, "p2", p.p2, "> 0");
  Check(p.eps2 > 0, "eps2", p.eps2, "> 0");
  Check(p.k_y > 0, "k_y", p.k_y, "> 0");
  Check(p.min_denominator > 0 && p.min_denominator < 1, "min_denominator", p.min_denominator,
        "0 < x < 1");
  Check(p.v_ref_scale > 0, "v_ref_scale", p.v_ref_scale, "> 0");
  Check(p.v_min_m_s <= 0, "v_min_m_s", p.v_min_m_s, "<= 0");
  Check(p.v_max_m_s > 0, "v_max_m_s", p.v_max_m_s, "> 0");
  Check(p.omega_max_rad_s > 0, "omega_max_rad_s", p.omega_max_rad_s, "> 0");
  Check(p.lead_max_m > 0, "lead_max_m", p.lead_max_m, "> 0");
  Check(p.turn_exit_rad > 0, "turn_exit_rad", p.turn_exit_rad, "> 0");
  Check(p.turn_enter_rad > p.turn_exit_rad && p.turn_enter_rad <= kPi, "turn_enter_rad",
        p.turn_enter_rad, "turn_exit_rad < x <= pi");
  Check(p.turn_gain > 0, "turn_gain", p.turn_gain, "> 0");
  Check(p.turn_rate_max_rad_s > 0, "turn_rate_max_rad_s", p.turn_rate_max_rad_s, "> 0");
  Check(p.track_width_m > 0, "track_width_m", p.track_width_m, "> 0");
  Check(p.speed_per_duty_m_s > 0, "speed_per_duty_m_s", p.speed_per_duty_m_s, "> 0");
  Check(p.pwm_period_us > 0, "pwm_period_us", p.pwm_period_us, "> 0");
  Check(p.duty_max > 0 && p.duty_max <= 1, "duty_max", p.duty_max, "0 < x <= 1");
  Check(p.dead_zone_us >= 0 && p.dead_zone_us < p.duty_max * p.pwm_period_us, "dead_zone_us",
        p.dead_zone_us, "0 <= x < duty_max * pwm_period_us");
  Check(p.dead_zone_blend_m_s > 0, "dead_zone_blend_m_s", p.dead_zone_blend_m_s, "> 0");
  Check(p.track_kp >= 0, "track_kp", p.track_kp, ">= 0");
  Check(p.track_ki >= 0, "track_ki", p.track_ki, ">= 0");
  Check(p.track_integral_max >= 0, "track_integral_max", p.track_integral_max, ">= 0");
  Check(p.sample_time_s > 0, "sample_time_s", p.sample_time_s, "> 0");
}

ControllerOutput SmcRobustStep(const SmcRobustParams& p, const SmcRobustState& state,
                               const ControllerInput& in, SmcRobustState* next) {
  const double ts = p.sample_time_s;
  const double xr = in.pose.x_m, yr = in.pose.y_m, psir = in.pose.psi_rad;
  const double vr = std::min(p.v_ref_scale * std::max(in.v_ref_m_s, 0.0), p.v_max_m_s);
  const double psid = in.psi_ref_rad;
  const double heading_error = AngleDiff(psid, psir);
  const bool turning = std::fabs(heading_error) > (state.turning ? p.turn_exit_rad
                                                                 : p.turn_enter_rad);
  SmcRobustState n = state;
  n.turning = turning;
  ControllerOutput out;
  ControllerDiagnostics& d = out.diag;
  d.psi_e_rad = heading_error;
  double v_c = 0.0, w_c = 0.0;
  if (turning) {
    d.mode = ControlMode::kTurnInPlace;
    d.omega_unsat = p.turn_gain * heading_error;
    w_c = std::clamp(d.omega_unsat, -p.turn_rate_max_rad_s, p.turn_rate_max_rad_s);
    d.omega_saturated = w_c != d.omega_unsat;
    n.anchored = false;  // tracking restarts on the robot
  } else {
    const bool anchored = state.anchored;
    const double xv = anchored ? state.x_v_m : xr, yv = anchored ? state.y_v_m : yr;
    const double psid_prev = anchored ? state.psi_ref_prev_rad : psid;
    const double vr_prev = anchored ? state.v_ref_prev_m_s : vr;
    const double c = std::cos(psir), s = std::sin(psir);
    const double dx = xv - xr, dy = yv - yr;
    const double xe = c * dx + s * dy, ye = -s * dx + c * dy;
    d.x_e_m = xe;
    d.y_e_m = ye;
    const double wd =
        std::clamp(AngleDiff(psid, psid_prev) / ts, -p.omega_max_rad_s, p.omega_max_rad_s);
    const double vr_dot = (vr - vr_prev) / ts;
    const double a = p.k_y * vr * ye;
    d.s1 = xe;
    d.s2 = heading_error + std::atan(a);
    const double s1 = d.s1, s2 = d.s2;
    const double cpe = std::cos(heading_error), spe = std::sin(heading_error);
    d.v_unsat =
        p.q1 * s1 + p.p1 * s1 / (std::fabs(s1) + p.eps1) + in.omega_rad_s * ye + vr * cpe;
    const double big_d = 1.0 + a * a;
    const double numerator = p.q2 * s2 + p.p2 * s2 / (std::fabs(s2) + p.eps2) + wd +
                             p.k_y * (ye * vr_dot + vr * vr * spe) / big_d;
    double denominator = 1.0 + p.k_y * xe * vr / big_d;
    if (denominator < p.min_denominator) {
      denominator = p.min_denominator;
      d.denominator_guarded = true;
    }
    d.omega_unsat = numerator / denominator;
    v_c = std::clamp(d.v_unsat, p.v_min_m_s, p.v_max_m_s);
    w_c = std::clamp(d.omega_unsat, -p.omega_max_rad_s, p.omega_max_rad_s);
    d.v_saturated = v_c != d.v_unsat;
    d.omega_saturated = w_c != d.omega_unsat;

    // The virtual vehicle moves on along the APF's direction; its lead is bounded.
    // cos/sin psi_d from those of psi_r and psi_e (psi_d = psi_r + psi_e).
    const double cd = c * cpe - s * spe, sd = s * cpe + c * spe;
    double nx = xv + ts * vr * cd, ny = yv + ts * vr * sd;
    const double lead = std::sqrt((nx - xr) * (nx - xr) + (ny - yr) * (ny - yr));
    if (lead > p.lead_max_m) {
      nx = xr + (nx - xr) * (p.lead_max_m / lead);
      ny = yr + (ny - yr) * (p.lead_max_m / lead);
    }
    n.x_v_m = nx;
    n.y_v_m = ny;
    n.anchored = true;
    n.psi_ref_prev_rad = psid;
    n.v_ref_prev_m_s = vr;
  }
  out.v_cmd = v_c;
  out.omega_cmd = w_c;

  const double half = 0.5 * p.track_width_m;
  const TrackCommand left = TrackStep(p, v_c - w_c * half, in.v_m_s - in.omega_rad_s * half,
                                      state.integral_left, &n.integral_left);
  const TrackCommand right = TrackStep(p, v_c + w_c * half, in.v_m_s + in.omega_rad_s * half,
                                       state.integral_right, &n.integral_right);
  out.pwm = {p.pwm_period_us * left.duty, p.pwm_period_us * right.duty};
  d.pwm_clipped = left.clipped || right.clipped;
  *next = n;
  return out;
}

SmcRobustController::SmcRobustController(SmcRobustParams params) : params_(params) {
  ValidateSmcRobustParams(params_);
  Reset();
}

void SmcRobustController::Configure(const ControllerSettings& settings) {
  params_ = detail::ConfiguredParams(params_, settings, Fields, ValidateSmcRobustParams, Name());
  Reset();
}

ControllerSettings SmcRobustController::Settings() const {
  return detail::SettingsOf(params_, Fields);
}

ControllerEntry SmcRobustControllerEntry() {
  return {"smc-robust",
          "sliding-mode tracking of a virtual vehicle, turn in place, dead-zone compensation",
          [](double ts) {
            SmcRobustParams p;
            p.sample_time_s = ts;
            return std::make_unique<SmcRobustController>(p);
          }};
}

}  // namespace ugv
