// smc-robust (control/smc_robust.h): virtual-vehicle tracking, turn in place,
// dead-zone compensation, the track-speed loop; and that every registered
// controller's step is free of heap allocations.

#include "ugv/control/smc_robust.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/model/kinematics.h"

// Counts heap allocations while g_counting is set (this test binary only).
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void CountAllocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

// GCC sees free() in the replaced delete and, inlining the replaced new, takes it
// for a mismatch; here both sides use malloc/free on purpose.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  CountAllocation();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  CountAllocation();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace ugv {
namespace {

// Drives an ideal unicycle with the controller's (v_c, omega_c) for `steps` samples.
struct Unicycle {
  Pose2 q;
  BodyTwist twist;
  ControllerOutput Step(Controller& c, double v_ref, double psi_ref) {
    ControllerInput in;
    in.pose = q;
    in.v_m_s = twist.v_m_s;
    in.omega_rad_s = twist.omega_rad_s;
    in.v_ref_m_s = v_ref;
    in.psi_ref_rad = psi_ref;
    const ControllerOutput out = c.Compute(in);
    twist = {out.v_cmd, out.omega_cmd};
    q = IntegrateUnicycle(q, twist, 0.1);
    return out;
  }
};

TEST(SmcRobust, EveryControllerStepIsFreeOfHeapAllocations) {
  for (const std::string& name : ControllerNames()) {
    auto c = MakeController(name);
    ControllerInput in;
    in.v_ref_m_s = 0.45;
    g_allocations.store(0);
    g_counting.store(true);
    for (int k = 0; k < 200; ++k) {
      in.psi_ref_rad = WrapAngle(0.05 * k * k);  // small and large heading errors
      in.pose.x_m = 0.01 * k;
      in.v_m_s = 0.1 * (k % 3);
      in.omega_rad_s = 0.2 * ((k % 5) - 2);
      const ControllerOutput out = c->Compute(in);
      if (!std::isfinite(out.pwm.left_us)) break;
    }
    g_counting.store(false);
    EXPECT_EQ(g_allocations.load(), 0) << name;
  }
}

TEST(SmcRobust, TrackingErrorsAndSurfacesReachZeroOnANominalUnicycle) {
  // Unlike the thesis presets (x_e = Ts V_d by construction), the virtual vehicle is
  // a real reference: the robot catches up with it. Start 0.4 rad off the reference.
  auto c = MakeController("smc-robust");
  Unicycle u;
  u.q.psi_rad = 0.4;
  ControllerOutput out;
  for (int k = 0; k < 300; ++k) out = u.Step(*c, 0.4, 0.0);
  EXPECT_EQ(out.diag.mode, ControlMode::kTrack);
  EXPECT_LT(std::fabs(out.diag.s1), 1e-3);
  EXPECT_LT(std::fabs(out.diag.s2), 1e-3);
  EXPECT_LT(std::fabs(out.diag.x_e_m), 1e-3);
  EXPECT_LT(std::fabs(out.diag.y_e_m), 1e-3);
  // V_d = 0.4 is scaled by v_ref_scale = 0.5: the robot drives at 0.2 m/s, below v_max.
  EXPECT_NEAR(out.v_cmd, 0.2, 1e-3);
  EXPECT_FALSE(out.diag.v_saturated);
}

TEST(SmcRobust, LargeHeadingErrorTurnsInPlaceWithADifferentialCommandOutsideTheDeadZone) {
  auto c = MakeController("smc-robust");
  ControllerInput in;  // at rest, heading 0
  in.v_ref_m_s = 0.45;
  in.psi_ref_rad = 2.0;  // beyond turn_enter_rad = 1.0: turn left
  const ControllerOutput out = c->Compute(in);
  EXPECT_EQ(out.diag.mode, ControlMode::kTurnInPlace);
  EXPECT_EQ(out.v_cmd, 0.0);
  EXPECT_DOUBLE_EQ(out.omega_cmd, 1.2);  // turn_gain * 2.0 = 4 clamped to turn_rate_max
  const double dead_zone = c->Settings().at("dead_zone_us");
  EXPECT_LT(out.pwm.left_us, -dead_zone);
  EXPECT_GT(out.pwm.right_us, dead_zone);
  EXPECT_NEAR(out.pwm.left_us, -out.pwm.right_us, 1e-9);  // symmetric at rest
}

TEST(SmcRobust, TurnsInPlaceUntilTheHeadingErrorFallsBelowTheExitThresholdThenTracks) {
  auto c = MakeController("smc-robust");
  Unicycle u;
  bool turned = false;
  for (int k = 0; k < 100; ++k) {
    const ControllerOutput out = u.Step(*c, 0.45, kPi);
    if (k == 0) {
      EXPECT_EQ(out.diag.mode, ControlMode::kTurnInPlace);
    }
    if (out.diag.mode == ControlMode::kTrack) {
      EXPECT_LE(std::fabs(out.diag.psi_e_rad), 0.25);  // turn_exit_rad
      turned = true;
      break;
    }
    EXPECT_NEAR(u.q.x_m, 0.0, 1e-12);  // in place
  }
  EXPECT_TRUE(turned);
}

TEST(SmcRobust, TheVirtualVehicleLeadIsBounded) {
  // A robot that cannot move: the reference may not run away from it.
  auto c = MakeController("smc-robust");
  const double lead_max = c->Settings().at("lead_max_m");
  ControllerInput in;
  in.v_ref_m_s = 0.45;
  in.psi_ref_rad = 0.3;
  ControllerOutput out;
  for (int k = 0; k < 100; ++k) out = c->Compute(in);
  EXPECT_LE(std::hypot(out.diag.x_e_m, out.diag.y_e_m), lead_max + 1e-12);
  EXPECT_GT(std::hypot(out.diag.x_e_m, out.diag.y_e_m), 0.9 * lead_max);
}

TEST(SmcRobust, TheIntegralRaisesAStalledTrackCommandToTheDutyLimit) {
  // Stiction larger than any estimate: with the robot not moving the PWM keeps rising.
  auto c = MakeController("smc-robust");
  ControllerInput in;
  in.v_ref_m_s = 0.45;
  double previous = 0.0;
  ControllerOutput out;
  for (int k = 0; k < 20; ++k) {
    out = c->Compute(in);
    if (k > 0) {
      EXPECT_GE(out.pwm.left_us, previous);
    }
    previous = out.pwm.left_us;
  }
  const ControllerSettings s = c->Settings();
  EXPECT_DOUBLE_EQ(out.pwm.left_us, s.at("duty_max") * s.at("pwm_period_us"));
  EXPECT_TRUE(out.diag.pwm_clipped);
}

TEST(SmcRobust, DeadZoneSettingShiftsTheCommandByItsValue) {
  // Far enough from zero track speed (> dead_zone_blend_m_s) the compensation is the
  // full setting: two dead zones 1000 us apart give PWMs 1000 us apart.
  ControllerInput in;
  in.v_ref_m_s = 0.2;
  auto a = MakeController("smc-robust", {{"dead_zone_us", 2500.0}});
  auto b = MakeController("smc-robust", {{"dead_zone_us", 3500.0}});
  const ControllerOutput oa = a->Compute(in), ob = b->Compute(in);
  EXPECT_NEAR(ob.pwm.left_us - oa.pwm.left_us, 1000.0, 1e-9);
  EXPECT_NEAR(ob.pwm.right_us - oa.pwm.right_us, 1000.0, 1e-9);
}

TEST(SmcRobust, ControllerObjectEqualsPureStepSequence) {
  SmcRobustController c{SmcRobustParams{}};
  SmcRobustState s;
  for (int k = 0; k < 40; ++k) {
    ControllerInput in;
    in.pose = {0.01 * k, 0.002 * k, 0.05 * k};
    in.v_m_s = 0.1;
    in.v_ref_m_s = 0.4;
    in.psi_ref_rad = WrapAngle(0.2 * k);
    SmcRobustState next;
    const ControllerOutput a = SmcRobustStep(SmcRobustParams{}, s, in, &next);
    const ControllerOutput b = c.Compute(in);
    s = next;
    EXPECT_EQ(a.pwm.left_us, b.pwm.left_us);
    EXPECT_EQ(a.pwm.right_us, b.pwm.right_us);
  }
}

TEST(SmcRobust, EveryGainIsANamedSettingAndBadValuesAreInputErrors) {
  auto c = MakeController("smc-robust");
  const ControllerSettings s = c->Settings();
  for (const char* key : {"q1", "p1", "eps1", "q2", "p2", "eps2", "k_y", "lead_max_m",
                          "turn_enter_rad", "dead_zone_us", "track_kp", "track_ki", "v_max_m_s"})
    EXPECT_EQ(s.count(key), 1u) << key;
  c->Configure({{"q2", 2.5}});
  EXPECT_DOUBLE_EQ(c->Settings().at("q2"), 2.5);
  EXPECT_THAT(
      [&] {
        c->Configure({{"q3", 1.0}});
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("unknown setting 'q3'")));
  EXPECT_THAT(
      [&] {
        c->Configure({{"turn_exit_rad", 2.0}});
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("turn_enter_rad")));
  EXPECT_THAT(
      [&] {
        c->Configure({{"dead_zone_us", 15000.0}});
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("dead_zone_us")));
}

}  // namespace
}  // namespace ugv
