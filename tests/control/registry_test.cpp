// The controller registry: a controller defined and registered here, in the
// test binary (its own code plus one registration line), is made by name and
// flies a mission like the built-in ones.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "ugv/control/controller.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/simulator.h"

namespace ugv {
namespace {

/// The APF's speed as the speed command, a proportional heading loop.
class HeadingP final : public Controller {
 public:
  explicit HeadingP(double) {}
  std::string Name() const override { return "test-heading-p"; }
  void Configure(const ControllerSettings& settings) override {
    detail::SettingField fields[] = {{"k_psi", &k_psi_}};
    detail::ApplySettings(settings, fields, 1, Name());
  }
  ControllerSettings Settings() const override { return {{"k_psi", k_psi_}}; }
  void Reset() override {}
  ControllerOutput Compute(const ControllerInput& in) override {
    ControllerOutput out;
    out.v_cmd = std::clamp(in.v_ref_m_s, actuation_.v_min, actuation_.v_max);
    out.omega_cmd = std::clamp(k_psi_ * AngleDiff(in.psi_ref_rad, in.pose.psi_rad),
                               -actuation_.omega_max, actuation_.omega_max);
    out.pwm = MapToPwm(actuation_, out.v_cmd, out.omega_cmd, &out.diag);
    return out;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<HeadingP>(*this); }

 private:
  ActuationParams actuation_;
  double k_psi_ = 0.2;
};

// The one registration line.
const bool kRegistered =
    (RegisterController({"test-heading-p", "a test controller",
                         [](double ts) { return std::make_unique<HeadingP>(ts); }}),
     true);

TEST(ControllerRegistry, ListsTheBuiltInControllersFirstThenRegisteredOnes) {
  ASSERT_TRUE(kRegistered);
  EXPECT_THAT(ControllerNames(),
              ::testing::ElementsAre("smc", "smc-listing", "pid", "smc-robust", "test-heading-p"));
  for (const ControllerEntry& e : RegisteredControllers()) {
    EXPECT_EQ(MakeController(e.name)->Name(), e.name);
    EXPECT_FALSE(e.summary.empty()) << e.name;
  }
  EXPECT_DOUBLE_EQ(MakeController("test-heading-p", {{"k_psi", 0.5}})->Settings().at("k_psi"), 0.5);
}

TEST(ControllerRegistry, DuplicateOrEmptyEntriesAreInputErrors) {
  auto make = [](double ts) { return std::make_unique<HeadingP>(ts); };
  EXPECT_THROW(RegisterController({"pid", "again", make}), InputError);
  EXPECT_THROW(RegisterController({"", "no name", make}), InputError);
  EXPECT_THROW(RegisterController({"no-factory", "no make", nullptr}), InputError);
  EXPECT_THAT([] { MakeController("lqr"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("test-heading-p")));
}

TEST(ControllerRegistry, ARegisteredControllerFliesAMissionByName) {
  SimOptions o;
  o.controller = "test-heading-p";
  o.plant = ResolvePlantSpec("twin");
  o.record = false;
  const SimResult r = RunMission(BuiltinMission("obstacle-free"), o);
  EXPECT_EQ(r.controller, "test-heading-p");
  EXPECT_GT(r.metrics.steps, 0);
  EXPECT_TRUE(r.metrics.success) << TerminationName(r.metrics.termination);
}

}  // namespace
}  // namespace ugv
