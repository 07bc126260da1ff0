#include "ugv/control/smc_robust.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

BoundParameterTable<SmcRobustParams> MakeSmcRobustTable() {
  using P = SmcRobustParams;
  return BoundParameterTable<P>(
      "smc-robust",
      {{{"q1", "1/s", 1.0, Above(0), LogBounds(0.1, 5.0), "proportional reaching gain of s1"},
        &FieldOf<&P::q1>},
       {{"p1", "m/s", 0.05, Above(0), LogBounds(0.005, 0.5), "constant reaching gain of s1"},
        &FieldOf<&P::p1>},
       {{"eps1", "m", 0.05, Above(0), LogBounds(0.01, 0.5), "boundary layer of s1"},
        &FieldOf<&P::eps1>},
       {{"q2", "1/s", 1.0, Above(0), LogBounds(0.1, 5.0), "proportional reaching gain of s2"},
        &FieldOf<&P::q2>},
       {{"p2", "rad/s", 0.4, Above(0), LogBounds(0.05, 2.0), "constant reaching gain of s2"},
        &FieldOf<&P::p2>},
       {{"eps2", "rad", 0.3, Above(0), LogBounds(0.05, 1.0), "boundary layer of s2"},
        &FieldOf<&P::eps2>},
       {{"k_y", "s/m^2", 10.0, Above(0), LogBounds(1.0, 40.0), "lateral gain of s2"},
        &FieldOf<&P::k_y>},
       {{"min_denominator", "", 0.2, OpenInterval(0, 1), kNotTuned, "guard on 1 + k_y x_e v_r / D"},
        &FieldOf<&P::min_denominator>},
       {{"v_ref_scale", "", 0.5, Above(0), LinearBounds(0.2, 1.0),
         "c_v: reference speed per unit of the APF's V_d"},
        &FieldOf<&P::v_ref_scale>},
       {{"v_min_m_s", "m/s", 0.0, AtMost(0), kNotTuned, "lower bound of v_c"},
        &FieldOf<&P::v_min_m_s>},
       {{"v_max_m_s", "m/s", 0.30, Above(0), LinearBounds(0.15, 0.5), "upper bound of v_r and v_c"},
        &FieldOf<&P::v_max_m_s>},
       {{"omega_max_rad_s", "rad/s", 1.5, Above(0), LinearBounds(0.5, 3.0),
         "|omega_c| and |omega_d| bound"},
        &FieldOf<&P::omega_max_rad_s>},
       {{"lead_max_m", "m", 0.3, Above(0), LinearBounds(0.1, 1.0),
         "L_max, how far the virtual vehicle may lead"},
        &FieldOf<&P::lead_max_m>},
       {{"turn_enter_rad", "rad", 1.0, AtMost(kPi, "pi"), kNotTuned,
         "turn in place above this heading error"},
        &FieldOf<&P::turn_enter_rad>},
       {{"turn_exit_rad", "rad", 0.25, Above(0), kNotTuned, "track again below this heading error"},
        &FieldOf<&P::turn_exit_rad>},
       {{"turn_gain", "1/s", 2.0, Above(0), LogBounds(0.5, 5.0), "k_turn of the turn in place"},
        &FieldOf<&P::turn_gain>},
       {{"turn_rate_max_rad_s", "rad/s", 1.2, Above(0), LinearBounds(0.4, 2.5),
         "yaw rate bound of the turn in place"},
        &FieldOf<&P::turn_rate_max_rad_s>},
       {{"track_width_m", "m", 0.18, Above(0), kNotTuned, "B of the odometry"},
        &FieldOf<&P::track_width_m>},
       {{"speed_per_duty_m_s", "m/s", 0.64, Above(0), kNotTuned,
         "c_d: track speed per unit duty above the dead zone"},
        &FieldOf<&P::speed_per_duty_m_s>},
       {{"dead_zone_us", "us", 3200.0, AtLeast(0), kNotTuned, "dead-zone compensation"},
        &FieldOf<&P::dead_zone_us>},
       {{"dead_zone_blend_m_s", "m/s", 0.02, Above(0), kNotTuned,
         "v_blend: full compensation above this track speed"},
        &FieldOf<&P::dead_zone_blend_m_s>},
       {{"track_kp", "duty s/m", 0.5, AtLeast(0), LogBounds(0.05, 2.0),
         "k_p of the track-speed loop"},
        &FieldOf<&P::track_kp>},
       {{"track_ki", "duty/m", 3.0, AtLeast(0), LogBounds(0.3, 10.0),
         "k_i of the track-speed loop"},
        &FieldOf<&P::track_ki>},
       {{"track_integral_max", "duty", 0.25, AtLeast(0), kNotTuned,
         "I_max of the track-speed loop"},
        &FieldOf<&P::track_integral_max>},
       {{"duty_max", "", 0.6, LeftOpenInterval(0, 1), kNotTuned, "PWM limit as a duty"},
        &FieldOf<&P::duty_max>},
       {{"pwm_period_us", "us", 20000.0, Above(0), kNotTuned, "T_pwm"},
        &FieldOf<&P::pwm_period_us>},
       {{"sample_time_s", "s", 0.1, Above(0), kNotTuned, "Ts of the loop", true},
        &FieldOf<&P::sample_time_s>}},
      {{"turn_enter_rad", "> turn_exit_rad",
        [](const ParameterLookup& v) { return v("turn_enter_rad") > v("turn_exit_rad"); }},
       {"dead_zone_us", "< duty_max * pwm_period_us", [](const ParameterLookup& v) {
          return v("dead_zone_us") < v("duty_max") * v("pwm_period_us");
        }}});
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
  const double raw =
      target_m_s / p.speed_per_duty_m_s + p.track_kp * error + direction * integral + dead_zone;
  TrackCommand c;
  c.duty = std::clamp(raw, -p.duty_max, p.duty_max);
  c.clipped = c.duty != raw;
  // The integral is a magnitude in the direction of motion (friction and gain deficits
  // do not change sign with it); frozen while clipping in the direction it would push.
  const double step = direction * p.track_ki * error * p.sample_time_s;
  const bool deepens = c.clipped && direction * step > 0.0 && Sign(raw) == direction;
  *next_integral =
      deepens ? integral : std::clamp(integral + step, -p.track_integral_max, p.track_integral_max);
  return c;
}

}  // namespace

ControllerOutput SmcRobustStep(const SmcRobustParams& p, const SmcRobustState& state,
                               const ControllerInput& in, SmcRobustState* next) {
  const double ts = p.sample_time_s;
  const double xr = in.pose.x_m, yr = in.pose.y_m, psir = in.pose.psi_rad;
  const double vr = std::min(p.v_ref_scale * std::max(in.v_ref_m_s, 0.0), p.v_max_m_s);
  const double psid = in.psi_ref_rad;
  const double heading_error = AngleDiff(psid, psir);
  const bool turning =
      std::fabs(heading_error) > (state.turning ? p.turn_exit_rad : p.turn_enter_rad);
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
    d.v_unsat = p.q1 * s1 + p.p1 * s1 / (std::fabs(s1) + p.eps1) + in.omega_rad_s * ye + vr * cpe;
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

const BoundParameterTable<SmcRobustParams>& SmcRobustParameterTable() {
  static const BoundParameterTable<SmcRobustParams> table = MakeSmcRobustTable();
  return table;
}

SmcRobustParams::SmcRobustParams() { SmcRobustParameterTable().SetDefaults(*this); }

SmcRobustController::SmcRobustController(SmcRobustParams params) : params_(params) {
  SmcRobustParameterTable().Check(params_, Name());
  Reset();
}

void SmcRobustController::Configure(const ControllerSettings& settings) {
  params_ = SmcRobustParameterTable().Configured(params_, settings, Name());
  Reset();
}

ControllerSettings SmcRobustController::Settings() const {
  return SmcRobustParameterTable().Settings(params_);
}

ControllerEntry SmcRobustControllerEntry() {
  return {"smc-robust",
          "sliding-mode tracking of a virtual vehicle, turn in place, dead-zone compensation",
          SmcRobustParameterTable().table(), [](const ParameterValues& v) {
            return std::make_unique<SmcRobustController>(
                SmcRobustParameterTable().With(SmcRobustParams{}, v));
          }};
}

}  // namespace ugv
