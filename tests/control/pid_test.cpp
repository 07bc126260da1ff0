// PID baseline and the controller factory.

#include "ugv/control/pid.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ugv/core/error.h"

namespace ugv {
namespace {

TEST(Pid, IntegralFreezesWhileSaturatedInErrorDirection) {
  const PidGains g{1.0, 2.0, 0.0, 0.0};
  PidLoopState s;
  for (int k = 0; k < 50; ++k) {
    PidLoopState next;
    const PidStepResult r = PidLoopStep(g, s, /*error=*/5.0, 0.0, false, -1.0, 1.0, 0.1, &next);
    EXPECT_DOUBLE_EQ(r.output, 1.0);
    s = next;
  }
  // kp e = 5 saturates from the first step: the integral never starts winding up.
  EXPECT_DOUBLE_EQ(s.integral, 0.0);
  // Error sign flips: output leaves saturation at once (no wound-up integral to unwind).
  PidLoopState next;
  const PidStepResult r = PidLoopStep(g, s, -0.5, 0.0, false, -1.0, 1.0, 0.1, &next);
  EXPECT_DOUBLE_EQ(r.output, -0.5);
}

TEST(Pid, IntegralIsBoundedToOutputRange) {
  const PidGains g{0.0, 10.0, 0.0, 0.0};
  PidLoopState s;
  for (int k = 0; k < 100; ++k) {
    PidLoopState next;
    PidLoopStep(g, s, 0.05, 0.0, false, -0.2, 0.2, 0.1, &next);
    s = next;
  }
  EXPECT_LE(s.integral, 0.2 + 1e-15);
}

TEST(Pid, DerivativeIsOnFilteredMeasurement) {
  const PidGains g{0.0, 0.0, 1.0, 0.3};
  PidLoopState s, next;
  PidLoopStep(g, s, 0.0, 0.0, false, -10, 10, 0.1, &next);  // first sample: no derivative
  s = next;
  // Measurement jumps by 0.1 in one sample: rate 1.0, filtered by Ts/(tau+Ts) = 0.25; D term = -kd
  // d_f.
  const PidStepResult r = PidLoopStep(g, s, 0.0, 0.1, false, -10, 10, 0.1, &next);
  EXPECT_NEAR(next.derivative, 0.25, 1e-12);
  EXPECT_NEAR(r.output, -0.25, 1e-12);
}

TEST(Pid, AngularMeasurementDifferenceIsWrapped) {
  const PidGains g{0.0, 0.0, 1.0, 0.0};
  PidLoopState s, next;
  PidLoopStep(g, s, 0.0, 3.1, true, -100, 100, 0.1, &next);
  s = next;
  PidLoopStep(g, s, 0.0, -3.1, true, -100, 100, 0.1, &next);
  EXPECT_NEAR(next.derivative, (2.0 * M_PI - 6.2) / 0.1, 1e-9);
}

TEST(Pid, HeadingLoopActsOnWrappedError) {
  PidController pid{PidParams{}};
  ControllerInput in;
  in.pose.psi_rad = 3.0;
  in.psi_ref_rad = -3.0;  // wrapped error +0.283: turn left, not right
  const ControllerOutput out = pid.Compute(in);
  EXPECT_GT(out.omega_cmd, 0.0);
}

TEST(ControllerFactory, KnowsTheThreeControllers) {
  for (const std::string& name : ControllerNames()) EXPECT_EQ(MakeController(name)->Name(), name);
}

TEST(ControllerFactory, UnknownNameIsAnInputError) {
  try {
    MakeController("lqr");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown controller 'lqr'"), std::string::npos);
  }
}

TEST(ControllerFactory, UnknownSettingNamesTheKey) {
  try {
    MakeController("pid", {{"speed_kq", 1.0}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("speed_kq"), std::string::npos);
  }
}

TEST(ControllerFactory, SettingsRoundTrip) {
  auto c = MakeController("smc", {{"q1", 1.5}});
  EXPECT_DOUBLE_EQ(c->Settings().at("q1"), 1.5);
  EXPECT_THROW(MakeController("smc", {{"eps1", 2.0}}), InputError);
}

TEST(ControllerFactory, ResetReproducesTheSameOutputs) {
  for (const std::string& name : ControllerNames()) {
    auto c = MakeController(name);
    std::vector<double> first, second;
    for (int pass = 0; pass < 2; ++pass) {
      c->Reset();
      for (int k = 0; k < 30; ++k) {
        ControllerInput in;
        in.pose = {0.01 * k, 0.0, 0.05 * std::sin(k)};
        in.v_m_s = 0.1;
        in.v_ref_m_s = 0.3 + 0.01 * k;
        in.psi_ref_rad = 0.2 * std::cos(k);
        (pass == 0 ? first : second).push_back(c->Compute(in).pwm.left_us);
      }
    }
    EXPECT_EQ(first, second) << name;
  }
}

}  // namespace
}  // namespace ugv
