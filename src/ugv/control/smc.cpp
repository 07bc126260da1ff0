#include "ugv/control/smc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

// The listing's wrap: one conditional shift by 2 pi (Appendix A, lines 62-64).
double ListingWrap(double a) {
  if (std::fabs(a) > kPi) a -= kTwoPi * (a > 0 ? 1.0 : -1.0);
  return a;
}

BoundParameterTable<SmcParams> MakeSmcTable(SmcVariant variant) {
  using T = BoundParameterTable<SmcParams>;
  const bool listing = variant == SmcVariant::kListing;
  std::vector<T::Row> rows = {
      {{"q1", "1/s", 0.90, Above(0), LogBounds(0.05, 5.0), "proportional reaching gain of s1"},
       &FieldOf<&SmcParams::q1>},
      {{"p1", "", listing ? 0.7 : 0.77, Above(0), LogBounds(0.05, 5.0),
        "constant reaching gain of s1 (Table 4.1: 0.77, listing: 0.7)"},
       &FieldOf<&SmcParams::p1>},
      {{"eps1", "", 0.30, OpenInterval(0, 1), LinearBounds(0.02, 0.98), "boundary layer of s1"},
       &FieldOf<&SmcParams::eps1>},
      {{"q2", "1/s", 0.01, Above(0), LogBounds(0.001, 1.0), "proportional reaching gain of s2"},
       &FieldOf<&SmcParams::q2>},
      {{"p2", "", 0.50, Above(0), LogBounds(0.05, 5.0), "constant reaching gain of s2"},
       &FieldOf<&SmcParams::p2>},
      {{"eps2", "", 0.90, OpenInterval(0, 1), LinearBounds(0.02, 0.98), "boundary layer of s2"},
       &FieldOf<&SmcParams::eps2>},
      {{"sample_time_s", "s", 0.1, Above(0), kNotTuned, "Ts of the loop", true},
       &FieldOf<&SmcParams::sample_time_s>},
      {{"min_denominator", "", 1e-3, OpenInterval(0, 1), kNotTuned, "guard on |1 + x_e v_d / D|"},
       &FieldOf<&SmcParams::min_denominator>}};
  for (T::Row& r : ActuationRows<SmcParams>(true)) rows.push_back(std::move(r));
  return T(listing ? "smc-listing" : "smc", std::move(rows), {ActuationRelation()});
}

}  // namespace

const BoundParameterTable<SmcParams>& SmcParameterTable(SmcVariant variant) {
  static const BoundParameterTable<SmcParams> equation = MakeSmcTable(SmcVariant::kEquation);
  static const BoundParameterTable<SmcParams> listing = MakeSmcTable(SmcVariant::kListing);
  return variant == SmcVariant::kListing ? listing : equation;
}

SmcParams::SmcParams() { SmcParameterTable(SmcVariant::kEquation).SetDefaults(*this); }

SmcParams SmcEquationPreset(double sample_time_s) {
  SmcParams p;
  SmcParameterTable(SmcVariant::kEquation).SetDefaults(p, sample_time_s);
  return p;
}

SmcParams SmcListingPreset(double sample_time_s) {
  SmcParams p;
  p.variant = SmcVariant::kListing;
  SmcParameterTable(SmcVariant::kListing).SetDefaults(p, sample_time_s);
  return p;
}

SmcState SmcInitialState(const SmcParams& p) {
  SmcState s;
  // The listing initialises psid_prec = vd_prec = 0 and uses them on the first call.
  s.has_previous = p.variant == SmcVariant::kListing;
  return s;
}

ControllerOutput SmcStep(const SmcParams& p, const SmcState& state, const ControllerInput& in,
                         SmcState* next) {
  const bool listing = p.variant == SmcVariant::kListing;
  const double ts = p.sample_time_s;
  const double vd = in.v_ref_m_s;
  const double psid = in.psi_ref_rad;
  const double psid_prev = state.has_previous ? state.psi_ref_prev_rad : psid;
  const double vd_prev = state.has_previous ? state.v_ref_prev_m_s : vd;
  const double wd = (listing ? psid - psid_prev : AngleDiff(psid, psid_prev)) / ts;
  const double vd_dot = (vd - vd_prev) / ts;

  // Reference point one sample ahead along the APF direction (thesis §4.2), in the robot
  // frame: R(psi_r)^T Ts V_d [cos psi_d, sin psi_d] = Ts V_d [cos psi_e, sin psi_e] with
  // psi_e = psi_d - psi_r (either wrap: cos and sin are 2 pi-periodic). One sin/cos pair
  // serves the errors and eq. 4.4.
  ControllerOutput out;
  ControllerDiagnostics& d = out.diag;
  d.psi_e_rad = listing ? ListingWrap(psid - in.pose.psi_rad) : AngleDiff(psid, in.pose.psi_rad);
  const double psie = d.psi_e_rad;
  const double cos_e = std::cos(psie), sin_e = std::sin(psie);
  d.x_e_m = vd * ts * cos_e;
  d.y_e_m = vd * ts * sin_e;
  const double xe = d.x_e_m, ye = d.y_e_m;

  // Surfaces (eq. 4.2).
  d.s1 = xe;
  d.s2 = psie + std::atan(vd * ye);
  const double s1 = d.s1, s2 = d.s2;

  // Control (eq. 4.4). With D = 1 + (y_e v_d)^2 > 0 and g = |s2| + eps2 > 0 the omega_c
  // fraction is evaluated with one division,
  //   omega_c = [(q2 s2 g + p2 sw + omega_d g) D + (y_e v_d' + v_d^2 sin psi_e) g]
  //             / [g (D + x_e v_d)],                      sw = s2 (text) or s1 (listing),
  // the same quotient multiplied through by g D; the guarded case keeps the text's form.
  const double big_d = 1.0 + (ye * vd) * (ye * vd);
  d.v_unsat = p.q1 * s1 + p.p1 * s1 / (std::fabs(s1) + p.eps1) + in.omega_rad_s * ye + vd * cos_e;
  const double g = std::fabs(s2) + p.eps2;
  const double sw = listing ? s1 : s2;
  const double feedforward = ye * vd_dot + vd * vd * sin_e;
  const double denominator_d = big_d + xe * vd;  // D (1 + x_e v_d / D)
  if (std::fabs(denominator_d) < p.min_denominator * big_d) {
    const double numerator = p.q2 * s2 + p.p2 * sw / g + wd + feedforward / big_d;
    d.omega_unsat = numerator / (denominator_d < 0 ? -p.min_denominator : p.min_denominator);
    d.denominator_guarded = true;
  } else {
    d.omega_unsat =
        ((p.q2 * s2 * g + p.p2 * sw + wd * g) * big_d + feedforward * g) / (g * denominator_d);
  }

  // Saturations (listing lines 76-86), then the PWM mapping (lines 88-101).
  const ActuationParams& a = p.actuation;
  out.v_cmd = std::clamp(d.v_unsat, a.v_min, a.v_max);
  out.omega_cmd = std::clamp(d.omega_unsat, -a.omega_max, a.omega_max);
  d.v_saturated = out.v_cmd != d.v_unsat;
  d.omega_saturated = out.omega_cmd != d.omega_unsat;
  out.pwm = MapToPwm(a, out.v_cmd, out.omega_cmd, &d);

  next->psi_ref_prev_rad = psid;
  next->v_ref_prev_m_s = vd;
  next->has_previous = true;
  return out;
}

SmcController::SmcController(SmcParams params) : params_(params) {
  SmcParameterTable(params_.variant).Check(params_, Name());
  Reset();
}

std::string SmcController::Name() const {
  return params_.variant == SmcVariant::kListing ? "smc-listing" : "smc";
}

void SmcController::Configure(const ControllerSettings& settings) {
  params_ = SmcParameterTable(params_.variant).Configured(params_, settings, Name());
  Reset();
}

ControllerSettings SmcController::Settings() const {
  return SmcParameterTable(params_.variant).Settings(params_);
}

namespace {
ControllerEntry SmcEntry(SmcVariant variant, const char* summary) {
  const BoundParameterTable<SmcParams>& t = SmcParameterTable(variant);
  return {t.table()->owner(), summary, t.table(), [variant](const ParameterValues& v) {
            const SmcParams base =
                variant == SmcVariant::kListing ? SmcListingPreset() : SmcEquationPreset();
            return std::make_unique<SmcController>(SmcParameterTable(variant).With(base, v));
          }};
}
}  // namespace

ControllerEntry SmcControllerEntry() {
  return SmcEntry(SmcVariant::kEquation, "sliding-mode control, thesis Table 4.1 / eq. 4.4");
}

ControllerEntry SmcListingControllerEntry() {
  return SmcEntry(SmcVariant::kListing, "sliding-mode control as the Appendix A listing");
}

}  // namespace ugv
