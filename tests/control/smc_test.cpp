// SMC (eq. 4.2-4.4, Appendix A) against hand-computed values. Expected numbers
// were computed by hand-written arithmetic on the thesis's formulas, outside this code.

#include "ugv/control/smc.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ugv/model/kinematics.h"

namespace ugv {
namespace {

constexpr double kTol = 1e-12;

// Pose (1, 0.5, 0.3), omega_r = 0.2, V_d = 0.3, psi_d = 0.5; previous refs 0.45 rad, 0.25 m/s.
ControllerInput Case() {
  ControllerInput in;
  in.pose = {1.0, 0.5, 0.3};
  in.v_m_s = 0.1;
  in.omega_rad_s = 0.2;
  in.v_ref_m_s = 0.3;
  in.psi_ref_rad = 0.5;
  return in;
}

SmcState Previous(double psi, double v) {
  SmcState s;
  s.psi_ref_prev_rad = psi;
  s.v_ref_prev_m_s = v;
  s.has_previous = true;
  return s;
}

TEST(Smc, Equation44MatchesHandComputedValues) {
  SmcState next;
  const ControllerOutput out = SmcStep(SmcEquationPreset(), Previous(0.45, 0.25), Case(), &next);
  EXPECT_NEAR(out.diag.x_e_m, 0.029401997335237275, kTol);
  EXPECT_NEAR(out.diag.y_e_m, 0.005960079923851796, kTol);
  EXPECT_NEAR(out.diag.s1, 0.029401997335237275, kTol);
  EXPECT_NEAR(out.diag.s2, 0.20178802207170393, kTol);
  EXPECT_NEAR(out.diag.v_unsat, 0.39040299359601, kTol);
  EXPECT_NEAR(out.diag.omega_unsat, 0.6090786504446453, kTol);
}

TEST(Smc, OmegaSaturatesAtUpperLimitAndMapsToPwm) {
  SmcState next;
  const ControllerOutput out = SmcStep(SmcEquationPreset(), Previous(0.45, 0.25), Case(), &next);
  EXPECT_NEAR(out.v_cmd, 0.39040299359601, kTol);
  EXPECT_FALSE(out.diag.v_saturated);
  EXPECT_DOUBLE_EQ(out.omega_cmd, 0.10);
  EXPECT_TRUE(out.diag.omega_saturated);
  EXPECT_NEAR(out.pwm.left_us, 20000.0 * (0.39040299359601 - 0.1), 1e-8);
  EXPECT_NEAR(out.pwm.right_us, 20000.0 * (0.39040299359601 + 0.1), 1e-8);
  EXPECT_FALSE(out.diag.pwm_clipped);
}

TEST(Smc, VelocitySaturatesAtBothLimitsAndOmegaAtLowerLimit) {
  // V_d = 0.8 straight ahead: v_c = q1 s1 + p1 s1/(|s1|+eps1) + V_d > 0.45.
  ControllerInput in;
  in.v_ref_m_s = 0.8;
  SmcState next;
  ControllerOutput out =
      SmcStep(SmcEquationPreset(), SmcInitialState(SmcEquationPreset()), in, &next);
  EXPECT_TRUE(out.diag.v_saturated);
  EXPECT_DOUBLE_EQ(out.v_cmd, 0.45);
  // Reference behind the robot: v_d cos(psi_e) < 0 gives v_c < 0, clipped to 0; psi_e = -2.5
  // saturates omega low.
  in.v_ref_m_s = 0.3;
  in.psi_ref_rad = -2.5;
  out = SmcStep(SmcEquationPreset(), SmcInitialState(SmcEquationPreset()), in, &next);
  EXPECT_LT(out.diag.v_unsat, 0.0);
  EXPECT_DOUBLE_EQ(out.v_cmd, 0.0);
  EXPECT_DOUBLE_EQ(out.omega_cmd, -0.10);
  EXPECT_DOUBLE_EQ(out.pwm.left_us, 2000.0);
  EXPECT_DOUBLE_EQ(out.pwm.right_us, -2000.0);
}

TEST(Smc, PwmIsClippedToPlusMinus20000) {
  SmcParams p = SmcEquationPreset();
  p.actuation.v_max = 1.2;  // allows v_c + omega_c > 1
  ControllerInput in;
  in.v_ref_m_s = 1.5;
  in.psi_ref_rad = 0.3;
  SmcState next;
  const ControllerOutput out = SmcStep(p, SmcInitialState(p), in, &next);
  EXPECT_DOUBLE_EQ(out.v_cmd, 1.2);
  EXPECT_DOUBLE_EQ(out.omega_cmd, 0.1);
  EXPECT_TRUE(out.diag.pwm_clipped);
  EXPECT_DOUBLE_EQ(out.pwm.right_us, 20000.0);
  EXPECT_DOUBLE_EQ(out.pwm.left_us, 20000.0);  // 20000 (1.2 - 0.1) = 22000 clipped
}

TEST(Smc, ListingPresetMatchesAppendixAArithmeticOnFirstStep) {
  // The listing starts with psid_prec = vd_prec = 0, uses p1 = 0.7 and s1/(|s2|+eps2).
  const SmcParams p = SmcListingPreset();
  SmcState next;
  const ControllerOutput out = SmcStep(p, SmcInitialState(p), Case(), &next);
  EXPECT_NEAR(out.diag.v_unsat, 0.38415488389990515, kTol);
  EXPECT_NEAR(out.diag.omega_unsat, 5.006956882525897, 1e-11);
  EXPECT_DOUBLE_EQ(out.omega_cmd, 0.1);
  EXPECT_TRUE(next.has_previous);
  EXPECT_DOUBLE_EQ(next.psi_ref_prev_rad, 0.5);
  EXPECT_DOUBLE_EQ(next.v_ref_prev_m_s, 0.3);
}

TEST(Smc, EquationPresetFirstStepUsesOwnReferences) {
  // No previous step: omega_d = v_d' = 0, i.e. the same as previous refs equal to the current ones.
  SmcState next;
  const ControllerOutput first =
      SmcStep(SmcEquationPreset(), SmcInitialState(SmcEquationPreset()), Case(), &next);
  const ControllerOutput same = SmcStep(SmcEquationPreset(), Previous(0.5, 0.3), Case(), &next);
  EXPECT_DOUBLE_EQ(first.diag.omega_unsat, same.diag.omega_unsat);
  EXPECT_DOUBLE_EQ(first.diag.v_unsat, same.diag.v_unsat);
}

TEST(Smc, OmegaDIsWrappedInEquationPresetButNotInListing) {
  // Robot at the origin, V_d = 0: s1 = y_e = 0, s2 = psi_e = 3.1, D = 1, and
  // omega_c = q2 s2 + p2 (s2 or s1)/(|s2| + eps2) + omega_d.
  ControllerInput in;
  in.psi_ref_rad = 3.1;
  SmcState next;
  const ControllerOutput eq = SmcStep(SmcEquationPreset(), Previous(-3.1, 0.0), in, &next);
  const double wd_wrapped = (6.2 - 2.0 * M_PI) / 0.1;
  EXPECT_NEAR(eq.diag.omega_unsat, 0.031 + 0.5 * 3.1 / 4.0 + wd_wrapped, 1e-12);
  const ControllerOutput li = SmcStep(SmcListingPreset(), Previous(-3.1, 0.0), in, &next);
  EXPECT_NEAR(li.diag.omega_unsat, 0.031 + 0.0 + 62.0, 1e-10);
}

TEST(Smc, DenominatorGuardKeepsOutputFinite) {
  // psi_e = pi and V_d = sqrt(10): x_e = -Ts V_d, y_e = 0, so 1 + x_e V_d / D = 1 - 0.1 * 10 = 0.
  ControllerInput in;
  in.pose = {0.0, 0.0, 0.0};
  in.v_ref_m_s = std::sqrt(10.0);
  in.psi_ref_rad = M_PI;
  const SmcParams p = SmcEquationPreset();
  SmcState next;
  const ControllerOutput out = SmcStep(p, SmcInitialState(p), in, &next);
  EXPECT_TRUE(out.diag.denominator_guarded);
  EXPECT_TRUE(std::isfinite(out.diag.omega_unsat));
  EXPECT_TRUE(std::isfinite(out.pwm.left_us) && std::isfinite(out.pwm.right_us));
  EXPECT_LE(std::fabs(out.diag.omega_unsat), 1e4);  // |numerator| / min_denominator
}

TEST(Smc, SurfacesConvergeOnNominalUnicycle) {
  // Ideal unicycle driven by (v_c, omega_c); constant reference V_d = 0.3, psi_d = 0; start 0.5 rad
  // off.
  SmcController smc(SmcEquationPreset());
  Pose2 q{0.0, 0.0, 0.5};
  BodyTwist twist;
  double s1 = 0.0, s2 = 0.0, s2_first = 0.0;
  for (int k = 0; k < 400; ++k) {
    ControllerInput in;
    in.pose = q;
    in.v_m_s = twist.v_m_s;
    in.omega_rad_s = twist.omega_rad_s;
    in.v_ref_m_s = 0.3;
    in.psi_ref_rad = 0.0;
    const ControllerOutput out = smc.Compute(in);
    if (k == 0) s2_first = out.diag.s2;
    s1 = out.diag.s1;
    s2 = out.diag.s2;
    twist = {out.v_cmd, out.omega_cmd};
    q = IntegrateUnicycle(q, twist, 0.1);
  }
  EXPECT_NEAR(s2_first, -0.5 + std::atan(0.3 * 0.1 * 0.3 * std::sin(-0.5)), 1e-12);
  EXPECT_LT(std::fabs(s2), 1e-3);
  // s1 = x_e = Ts V_d cos(psi_e): the reference point stays one sample ahead.
  EXPECT_NEAR(s1, 0.1 * 0.3, 1e-4);
  EXPECT_LT(std::fabs(q.psi_rad), 1e-3);
}

TEST(Smc, ControllerObjectEqualsPureStepSequence) {
  SmcController smc(SmcListingPreset());
  SmcParams p = SmcListingPreset();
  SmcState s = SmcInitialState(p);
  for (int k = 0; k < 20; ++k) {
    ControllerInput in = Case();
    in.psi_ref_rad = 0.1 * k;
    in.v_ref_m_s = 0.02 * k;
    SmcState next;
    const ControllerOutput a = SmcStep(p, s, in, &next);
    const ControllerOutput b = smc.Compute(in);
    s = next;
    EXPECT_EQ(a.pwm.left_us, b.pwm.left_us);
    EXPECT_EQ(a.pwm.right_us, b.pwm.right_us);
  }
}

}  // namespace
}  // namespace ugv
