#include "ugv/control/pid.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

std::array<detail::SettingField, 14> Fields(PidParams& p) {
  return {{{"k_ff", &p.k_ff},
           {"speed_kp", &p.speed.kp},
           {"speed_ki", &p.speed.ki},
           {"speed_kd", &p.speed.kd},
           {"speed_tau_d_s", &p.speed.tau_d_s},
           {"heading_kp", &p.heading.kp},
           {"heading_ki", &p.heading.ki},
           {"heading_kd", &p.heading.kd},
           {"heading_tau_d_s", &p.heading.tau_d_s},
           {"sample_time_s", &p.sample_time_s},
           {"v_min", &p.actuation.v_min},
           {"v_max", &p.actuation.v_max},
           {"omega_max", &p.actuation.omega_max},
           {"pwm_scale_us", &p.actuation.pwm_scale_us}}};
}

void Check(bool ok, const char* name, double v, const char* range) {
  if (!ok) throw InputError(fmt::format("pid: {} = {} is out of range ({})", name, v, range));
}

}  // namespace

PidStepResult PidLoopStep(const PidGains& g, const PidLoopState& s, double error,
                          double measurement, bool angular, double out_min, double out_max,
                          double ts_s, PidLoopState* next) {
  PidLoopState n = s;
  double rate = 0.0;
  if (s.has_previous) {
    const double dm =
        angular ? AngleDiff(measurement, s.prev_measurement) : measurement - s.prev_measurement;
    rate = dm / ts_s;
    n.derivative = s.derivative + ts_s / (g.tau_d_s + ts_s) * (rate - s.derivative);
  } else {
    n.derivative = 0.0;  // no history: no derivative action on the first sample
  }
  n.prev_measurement = measurement;
  n.has_previous = true;

  PidStepResult r;
  r.unsaturated = g.kp * error + s.integral - g.kd * n.derivative;
  r.output = std::clamp(r.unsaturated, out_min, out_max);
  r.saturated = r.output != r.unsaturated;
  // Conditional integration: freeze while saturated in the direction the error pushes.
  const bool deepens =
      (r.unsaturated > out_max && error > 0) || (r.unsaturated < out_min && error < 0);
  if (!deepens) n.integral = std::clamp(s.integral + g.ki * error * ts_s, out_min, out_max);
  *next = n;
  return r;
}

void ValidatePidParams(const PidParams& p) {
  for (const PidGains* g : {&p.speed, &p.heading}) {
    const char* which = g == &p.speed ? "speed" : "heading";
    if (!(g->kp >= 0 && g->ki >= 0 && g->kd >= 0 && g->tau_d_s >= 0))
      throw InputError(fmt::format("pid: {} gains must be >= 0 (kp {}, ki {}, kd {}, tau_d_s {})",
                                   which, g->kp, g->ki, g->kd, g->tau_d_s));
  }
  Check(p.k_ff >= 0, "k_ff", p.k_ff, ">= 0");
  Check(p.sample_time_s > 0, "sample_time_s", p.sample_time_s, "> 0");
  Check(p.actuation.v_max > p.actuation.v_min, "v_max", p.actuation.v_max, "> v_min");
  Check(p.actuation.omega_max > 0, "omega_max", p.actuation.omega_max, "> 0");
  Check(p.actuation.pwm_scale_us > 0, "pwm_scale_us", p.actuation.pwm_scale_us, "> 0");
}

ControllerOutput PidStep(const PidParams& p, const PidState& state, const ControllerInput& in,
                         PidState* next) {
  const ActuationParams& a = p.actuation;
  ControllerOutput out;
  ControllerDiagnostics& d = out.diag;
  const double ff = p.k_ff * in.v_ref_m_s;
  const double e_v = in.v_ref_m_s - in.v_m_s;
  const double e_psi = AngleDiff(in.psi_ref_rad, in.pose.psi_rad);
  d.psi_e_rad = e_psi;
  // The speed loop's limits are those of v_c shifted by the feedforward, so the
  // anti-windup sees the real actuator limit.
  const PidStepResult v = PidLoopStep(p.speed, state.speed, e_v, in.v_m_s, false, a.v_min - ff,
                                      a.v_max - ff, p.sample_time_s, &next->speed);
  const PidStepResult w = PidLoopStep(p.heading, state.heading, e_psi, in.pose.psi_rad, true,
                                      -a.omega_max, a.omega_max, p.sample_time_s, &next->heading);
  d.v_unsat = ff + v.unsaturated;
  d.omega_unsat = w.unsaturated;
  out.v_cmd = std::clamp(ff + v.output, a.v_min, a.v_max);
  out.omega_cmd = w.output;
  d.v_saturated = v.saturated;
  d.omega_saturated = w.saturated;
  out.pwm = MapToPwm(a, out.v_cmd, out.omega_cmd, &d);
  return out;
}

PidController::PidController(PidParams params) : params_(params) {
  ValidatePidParams(params_);
  Reset();
}

void PidController::Configure(const ControllerSettings& settings) {
  params_ = detail::ConfiguredParams(params_, settings, Fields, ValidatePidParams, "pid");
  Reset();
}

ControllerSettings PidController::Settings() const {
  return detail::SettingsOf(params_, Fields);
}

ControllerEntry PidControllerEntry() {
  return {"pid", "PID loops on speed and heading", [](double ts) {
            PidParams p;
            p.sample_time_s = ts;
            return std::make_unique<PidController>(p);
          }};
}

}  // namespace ugv
