#pragma once
// Trajectory-tracking sliding mode controller (thesis §4.2-4.3, Appendix A; docs/simulation.md).
//
// Reference point from the APF output (thesis §4.2):
//   x_d = x_r + Ts V_d cos(psi_d),   y_d = y_r + Ts V_d sin(psi_d)
// Error in the robot frame:
//   [x_e, y_e, psi_e] = R(psi_r)^T [x_d - x_r, y_d - y_r, psi_d - psi_r],  psi_e wrapped
// Surfaces (eq. 4.2):       s1 = x_e,   s2 = psi_e + atan(v_d y_e)
// Reaching law (eq. 4.3):   s_i' = -q_i s_i - p_i s_i / (|s_i| + eps_i)
// Control (eq. 4.4), with omega_d = wrap(psi_d(k) - psi_d(k-1)) / Ts,
// v_d' = (v_d(k) - v_d(k-1)) / Ts, D = 1 + (y_e v_d)^2:
//   v_c     = q1 s1 + p1 s1 / (|s1| + eps1) + omega_r y_e + v_d cos(psi_e)
//   omega_c = [q2 s2 + p2 s2 / (|s2| + eps2) + omega_d + (y_e v_d' + v_d^2 sin(psi_e)) / D]
//             / (1 + x_e v_d / D)
// The denominator 1 + x_e v_d / D is kept at least `min_denominator` away from zero.
// Saturation v_c in [v_min, v_max], omega_c in [-omega_max, omega_max], then the
// shared PWM mapping (control/controller.h).
//
// Two presets (docs/simulation.md):
//   kEquation (name "smc"): the text above, Table 4.1 gains (p1 = 0.77); the
//     previous-step references start at the first step's own values.
//   kListing ("smc-listing"): the Appendix A code exactly: p1 = 0.7, the omega_c
//     numerator uses p2 s1 / (|s2| + eps2), omega_d is not wrapped, psi_e is
//     wrapped by one conditional 2 pi shift, and the previous-step references
//     start at 0 (so the first step sees a jump). The listing's robot speed
//     v_r = (v_x + v_y) / (cos psi + sin psi) is never used by the law and is omitted.

#include "ugv/control/controller.h"

namespace ugv {

enum class SmcVariant { kEquation, kListing };

/// The parameters of both presets; names, units, defaults, ranges and tuning bounds are
/// those of the parameter table (SmcParameterTable, smc.cpp; `ugv tune --help` prints it).
struct SmcParams {
  SmcParams();  ///< the kEquation preset at Ts = 0.1 s
  SmcVariant variant = SmcVariant::kEquation;
  double q1, p1, eps1;        ///< reaching gains and boundary layer of s1
  double q2, p2, eps2;        ///< reaching gains and boundary layer of s2
  double sample_time_s;       ///< Ts of the loop
  double min_denominator;     ///< guard on |1 + x_e v_d / D|
  ActuationParams actuation;  ///< saturations (0 <= v_c <= 0.45, |omega_c| <= 0.10) and PWM mapping
};

/// The parameter table of a preset: "smc" (Table 4.1) or "smc-listing" (p1 = 0.7).
const BoundParameterTable<SmcParams>& SmcParameterTable(SmcVariant variant);
/// Table 4.1 / eq. 4.4 preset.
SmcParams SmcEquationPreset(double sample_time_s = 0.1);
/// Appendix A listing preset.
SmcParams SmcListingPreset(double sample_time_s = 0.1);

struct SmcState {
  double psi_ref_prev_rad = 0.0;  ///< psi_d(k-1)
  double v_ref_prev_m_s = 0.0;    ///< v_d(k-1)
  bool has_previous = false;      ///< false: the equation preset uses this step's own values
};

/// The initial state of a preset (the listing starts with has_previous = true and zeros).
SmcState SmcInitialState(const SmcParams& p);

/// One controller step: a pure function. Writes the state for the next step to *next.
ControllerOutput SmcStep(const SmcParams& p, const SmcState& state, const ControllerInput& in,
                         SmcState* next);

/// The registry entries (controller.h) "smc" (SmcEquationPreset) and
/// "smc-listing" (SmcListingPreset).
ControllerEntry SmcControllerEntry();
ControllerEntry SmcListingControllerEntry();

class SmcController final : public Controller {
 public:
  explicit SmcController(SmcParams params);
  std::string Name() const override;
  void Configure(const ControllerSettings& settings) override;
  ControllerSettings Settings() const override;
  void Reset() override { state_ = SmcInitialState(params_); }
  ControllerOutput Compute(const ControllerInput& in) override {
    SmcState next;
    const ControllerOutput out = SmcStep(params_, state_, in, &next);
    state_ = next;
    return out;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<SmcController>(*this);
  }
  const SmcParams& params() const { return params_; }
  const SmcState& state() const { return state_; }

 private:
  SmcParams params_;
  SmcState state_;
};

}  // namespace ugv
