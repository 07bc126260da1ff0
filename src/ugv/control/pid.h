#pragma once
// PID baseline (docs/simulation.md; the earlier controllers the thesis compares against).
//
// Two loops, the same actuation mapping as the SMC (control/controller.h):
//   speed:    e_v   = V_d - v_r                 v_c     = k_ff V_d + PID_v(e_v)
//   heading:  e_psi = wrap(psi_d - psi_r)       omega_c = PID_psi(e_psi)
// Each PID (parallel form), with derivative on the measurement through a
// first-order filter (no derivative kick when a reference jumps):
//   u = kp e + I - kd d_f,   I(k+1) = I(k) + ki e Ts   (only when that does not deepen a
//   saturation) d_f(k) = d_f(k-1) + Ts / (tau_d + Ts) (dm/dt - d_f(k-1)),  dm/dt from the last two
//   measurements
//            (wrapped for the heading loop)
// Anti-windup is conditional integration (clamping): while the output is
// saturated the integral is frozen if the error would drive it further into
// the limit, and the integral itself is bounded to the output range.

#include "ugv/control/controller.h"

namespace ugv {

struct PidGains {
  double kp = 0.0;
  double ki = 0.0;       ///< [1/s]
  double kd = 0.0;       ///< [s]
  double tau_d_s = 0.2;  ///< derivative filter time constant [s], >= 0
};

struct PidLoopState {
  double integral = 0.0;
  double prev_measurement = 0.0;
  double derivative = 0.0;  ///< d_f
  bool has_previous = false;
};

struct PidStepResult {
  double output = 0.0;  ///< saturated
  double unsaturated = 0.0;
  bool saturated = false;
};

/// One PID step with output limits [out_min, out_max]; `angular` wraps the
/// measurement difference. Pure function.
PidStepResult PidLoopStep(const PidGains& g, const PidLoopState& s, double error,
                          double measurement, bool angular, double out_min, double out_max,
                          double ts_s, PidLoopState* next);

/// Gains tuned on the identified plant (docs/simulation.md, "PID tuning"). Names, units,
/// defaults, ranges and tuning bounds are those of the parameter table (PidParameterTable,
/// pid.cpp; `ugv tune --help` prints it).
struct PidParams {
  PidParams();  ///< the table's defaults at Ts = 0.1 s
  double k_ff;  ///< speed feedforward: v_c includes k_ff V_d (the SMC's duty-like mapping)
  PidGains speed;
  PidGains heading;
  double sample_time_s;
  ActuationParams actuation;  ///< v_min/v_max/omega_max bound the loops' outputs as for the SMC
};

const BoundParameterTable<PidParams>& PidParameterTable();

struct PidState {
  PidLoopState speed;
  PidLoopState heading;
};

ControllerOutput PidStep(const PidParams& p, const PidState& state, const ControllerInput& in,
                         PidState* next);

/// The registry entry (controller.h) "pid" (PidParams defaults).
ControllerEntry PidControllerEntry();

class PidController final : public Controller {
 public:
  explicit PidController(PidParams params);
  std::string Name() const override { return "pid"; }
  void Configure(const ControllerSettings& settings) override;
  ControllerSettings Settings() const override;
  void Reset() override { state_ = PidState{}; }
  ControllerOutput Compute(const ControllerInput& in) override {
    PidState next;
    const ControllerOutput out = PidStep(params_, state_, in, &next);
    state_ = next;
    return out;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<PidController>(*this);
  }
  const PidParams& params() const { return params_; }

 private:
  PidParams params_;
  PidState state_;
};

}  // namespace ugv
