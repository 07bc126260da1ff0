#include "ugv/control/pid.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

BoundParameterTable<PidParams> MakePidTable() {
  using T = BoundParameterTable<PidParams>;
  std::vector<T::Row> rows = {
      {{"k_ff", "", 1.0, AtLeast(0), LinearBounds(0.5, 1.5),
        "speed feedforward: v_c includes k_ff V_d"},
       &FieldOf<&PidParams::k_ff>},
      {{"speed_kp", "duty s/m", 0.8, AtLeast(0), LogBounds(0.05, 5.0), "speed loop: kp"},
       &FieldOf<&PidParams::speed, &PidGains::kp>},
      {{"speed_ki", "duty/m", 1.0, AtLeast(0), LogBounds(0.01, 5.0), "speed loop: ki"},
       &FieldOf<&PidParams::speed, &PidGains::ki>},
      {{"speed_kd", "duty s^2/m", 0.0, AtLeast(0), LinearBounds(0.0, 0.5), "speed loop: kd"},
       &FieldOf<&PidParams::speed, &PidGains::kd>},
      {{"speed_tau_d_s", "s", 0.2, AtLeast(0), kNotTuned,
        "speed loop: derivative filter time constant"},
       &FieldOf<&PidParams::speed, &PidGains::tau_d_s>},
      {{"heading_kp", "duty/rad", 0.35, AtLeast(0), LogBounds(0.05, 5.0), "heading loop: kp"},
       &FieldOf<&PidParams::heading, &PidGains::kp>},
      {{"heading_ki", "duty/(rad s)", 0.02, AtLeast(0), LogBounds(0.001, 1.0), "heading loop: ki"},
       &FieldOf<&PidParams::heading, &PidGains::ki>},
      {{"heading_kd", "duty s/rad", 0.05, AtLeast(0), LinearBounds(0.0, 0.5), "heading loop: kd"},
       &FieldOf<&PidParams::heading, &PidGains::kd>},
      {{"heading_tau_d_s", "s", 0.2, AtLeast(0), kNotTuned,
        "heading loop: derivative filter time constant"},
       &FieldOf<&PidParams::heading, &PidGains::tau_d_s>},
      {{"sample_time_s", "s", 0.1, Above(0), kNotTuned, "Ts of the loop", true},
       &FieldOf<&PidParams::sample_time_s>}};
  for (T::Row& r : ActuationRows<PidParams>(false)) rows.push_back(std::move(r));
  return T("pid", std::move(rows), {ActuationRelation()});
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

const BoundParameterTable<PidParams>& PidParameterTable() {
  static const BoundParameterTable<PidParams> table = MakePidTable();
  return table;
}

PidParams::PidParams() { PidParameterTable().SetDefaults(*this); }

PidController::PidController(PidParams params) : params_(params) {
  PidParameterTable().Check(params_, "pid");
  Reset();
}

void PidController::Configure(const ControllerSettings& settings) {
  params_ = PidParameterTable().Configured(params_, settings, "pid");
  Reset();
}

ControllerSettings PidController::Settings() const { return PidParameterTable().Settings(params_); }

ControllerEntry PidControllerEntry() {
  return {"pid", "PID loops on speed and heading", PidParameterTable().table(),
          [](const ParameterValues& v) {
            return std::make_unique<PidController>(PidParameterTable().With(PidParams{}, v));
          }};
}

}  // namespace ugv
