// The controller registry: a controller defined and registered here, in the
// test binary (its own code, its own parameter table and one registration line),
// is made by name, gets its help text, its checks and its tuning space from its
// table, and flies a mission like the built-in ones.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "test_temp.h"
#include "ugv/control/controller.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/simulator.h"
#include "ugv/sim/tuning.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

struct HeadingPParams {
  double k_psi;    ///< heading gain
  double v_scale;  ///< speed command per unit of V_d
};

/// The toy's one parameter table: everything about its parameters is written here.
const BoundParameterTable<HeadingPParams>& HeadingPTable() {
  using P = HeadingPParams;
  static const BoundParameterTable<P> table(
      "test-heading-p",
      {{{"k_psi", "1/s", 0.2, LeftOpenInterval(0, 5), LogBounds(0.05, 2.0), "heading gain"},
        &FieldOf<&P::k_psi>},
       {{"v_scale", "", 1.0, LeftOpenInterval(0, 1), LinearBounds(0.3, 1.0),
         "speed command per unit of V_d"},
        &FieldOf<&P::v_scale>}});
  return table;
}

/// The APF's speed (scaled) as the speed command, a proportional heading loop.
class HeadingP final : public Controller {
 public:
  explicit HeadingP(HeadingPParams p) : p_(p) { HeadingPTable().Check(p_, Name()); }
  std::string Name() const override { return "test-heading-p"; }
  void Configure(const ControllerSettings& settings) override {
    p_ = HeadingPTable().Configured(p_, settings, Name());
  }
  ControllerSettings Settings() const override { return HeadingPTable().Settings(p_); }
  void Reset() override {}
  ControllerOutput Compute(const ControllerInput& in) override {
    ControllerOutput out;
    out.v_cmd = std::clamp(p_.v_scale * in.v_ref_m_s, actuation_.v_min, actuation_.v_max);
    out.omega_cmd = std::clamp(p_.k_psi * AngleDiff(in.psi_ref_rad, in.pose.psi_rad),
                               -actuation_.omega_max, actuation_.omega_max);
    out.pwm = MapToPwm(actuation_, out.v_cmd, out.omega_cmd, &out.diag);
    return out;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<HeadingP>(*this); }

 private:
  HeadingPParams p_;
  ActuationParams actuation_;
};

ControllerEntry HeadingPEntry(const std::string& name = "test-heading-p") {
  return {name, "a test controller", HeadingPTable().table(), [](const ParameterValues& v) {
            return std::make_unique<HeadingP>(HeadingPTable().With(HeadingPParams{}, v));
          }};
}

// The one registration line.
const bool kRegistered = (RegisterController(HeadingPEntry()), true);

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path p = test::TempPath(name);
  std::ofstream(p) << text;
  return p.string();
}

TEST(ControllerRegistry, ListsTheBuiltInControllersFirstThenRegisteredOnes) {
  ASSERT_TRUE(kRegistered);
  EXPECT_THAT(ControllerNames(),
              ::testing::ElementsAre("smc", "smc-listing", "pid", "smc-robust", "test-heading-p"));
  for (const ControllerEntry& e : RegisteredControllers()) {
    EXPECT_EQ(MakeController(e.name)->Name(), e.name);
    EXPECT_FALSE(e.summary.empty()) << e.name;
    EXPECT_EQ(e.parameters->owner(), e.name);
    // Settings() of a default controller are the table's defaults, by name.
    EXPECT_EQ(MakeController(e.name)->Settings(), e.parameters->ToMap(e.parameters->Defaults()))
        << e.name;
  }
  EXPECT_DOUBLE_EQ(MakeController("test-heading-p", {{"k_psi", 0.5}})->Settings().at("k_psi"), 0.5);
}

TEST(ControllerRegistry, DuplicateOrIncompleteEntriesAreInputErrors) {
  EXPECT_THAT([] { RegisterController(HeadingPEntry("pid")); },
              ThrowsMessage<InputError>(HasSubstr("controller 'pid' is already registered")));
  EXPECT_THAT([] { RegisterController(HeadingPEntry("")); },
              ThrowsMessage<InputError>(HasSubstr("a controller needs a name")));
  ControllerEntry no_make = HeadingPEntry("no-factory");
  no_make.make = nullptr;
  EXPECT_THAT([&] { RegisterController(no_make); },
              ThrowsMessage<InputError>(HasSubstr("no way to make it")));
  ControllerEntry no_table = HeadingPEntry("no-table");
  no_table.parameters = nullptr;
  EXPECT_THAT([&] { RegisterController(no_table); },
              ThrowsMessage<InputError>(HasSubstr("no parameter table")));
  // The table's owner names the controller in every message: it must be the entry's name.
  EXPECT_THAT(
      [] { RegisterController(HeadingPEntry("other-name")); },
      ThrowsMessage<InputError>(HasSubstr("its parameter table is named 'test-heading-p'")));
  EXPECT_THAT([] { MakeController("lqr"); }, ThrowsMessage<InputError>(HasSubstr(
                                                 "unknown controller 'lqr' (known: smc, "
                                                 "smc-listing, pid, smc-robust, test-heading-p)")));
}

TEST(ParameterTable, ABadTableIsRefusedWhenBuilt) {
  auto table = [](ParameterSpec row) { return ParameterTable("t", {std::move(row)}); };
  EXPECT_THAT(
      [&] {
        table({"k", "", 7.0, Above(0), LogBounds(0.1, 5.0), ""});
      },
      ThrowsMessage<InputError>(HasSubstr("k: the default 7 is outside its tuning bounds")));
  EXPECT_THAT(
      [&] {
        table({"k", "", -1.0, Above(0), kNotTuned, ""});
      },
      ThrowsMessage<InputError>(HasSubstr("k: the default -1 is out of range (> 0)")));
  EXPECT_THAT(
      [&] {
        table({"k", "", 0.5, OpenInterval(0, 1), LinearBounds(0.0, 0.9), ""});
      },
      ThrowsMessage<InputError>(HasSubstr("tuning bounds [0, 0.9] are out of range")));
  EXPECT_THAT(
      [] {
        ParameterTable("t", {{"k", "", 1.0, AnyValue(), kNotTuned, ""},
                             {"k", "", 2.0, AnyValue(), kNotTuned, ""}});
      },
      ThrowsMessage<InputError>(HasSubstr("k: named twice")));
}

TEST(ControllerRegistry, ARegisteredControllersHelpComesFromItsTable) {
  const std::string help = FindController("test-heading-p").parameters->Help();
  // One line per parameter: name, unit, default, range, tuning bounds, meaning.
  EXPECT_THAT(help, ::testing::ContainsRegex("k_psi +1/s +0.2 +0 < x <= 5 +\\[0.05, 2\\] log +"
                                             "heading gain"));
  EXPECT_THAT(help, ::testing::ContainsRegex("v_scale +- +1 +0 < x <= 1 +\\[0.3, 1\\] +speed"));
}

TEST(ControllerRegistry, ARegisteredControllersTuningSpaceComesFromItsTable) {
  const GncConfig start = ResolveGnc(BuiltinMission("obstacle-free"), "test-heading-p");
  const TuneSpace space = DefaultTuneSpace(start);
  ASSERT_EQ(space.parameters.size(), 2u + 7u);  // its two rows, then the APF's seven
  const TuneParameter& k = space.parameters[0];
  EXPECT_EQ(k.name, "k_psi");
  EXPECT_FALSE(k.apf);
  EXPECT_EQ(k.lo, 0.05);
  EXPECT_EQ(k.hi, 2.0);
  EXPECT_TRUE(k.log);
  EXPECT_EQ(k.start, 0.2);
  EXPECT_EQ(space.parameters[1].name, "v_scale");
  EXPECT_EQ(space.parameters[2].name, "k_att");
  EXPECT_TRUE(space.parameters[2].apf);
  // A bounds file may narrow them, within the table's range only.
  const std::string ok =
      WriteTemp("heading_bounds.yaml",
                "version: 1\ncontrollers: {test-heading-p: {k_psi: {lo: 0.1, hi: 1}}}\n");
  EXPECT_EQ(LoadTuneSpace(ok, start).parameters[0].hi, 1.0);
  const std::string wide =
      WriteTemp("heading_wide.yaml",
                "version: 1\ncontrollers: {test-heading-p: {k_psi: {lo: 0.1, hi: 9}}}\n");
  EXPECT_THAT([&] { LoadTuneSpace(wide, start); },
              ThrowsMessage<InputError>(HasSubstr(
                  "bound 9 refused: test-heading-p: k_psi = 9 is out of range (0 < x <= 5)")));
}

TEST(ControllerRegistry, ARegisteredControllersSettingsAreChecked) {
  EXPECT_THAT(
      [] {
        ResolveController("test-heading-p", {{"k_psi", 7.0}});
      },
      ThrowsMessage<InputError>(
          HasSubstr("test-heading-p: k_psi = 7 is out of range (0 < x <= 5)")));
  EXPECT_THAT(
      [] {
        ResolveController("test-heading-p", {{"k_phi", 1.0}}, 0.1, "tuned.yaml");
      },
      ThrowsMessage<InputError>(HasSubstr("tuned.yaml: test-heading-p: unknown setting "
                                          "'k_phi' (known: k_psi, v_scale)")));
  const std::string file =
      WriteTemp("heading_settings.yaml",
                "version: 1\ncontroller: test-heading-p\ncontroller_settings: {k_psi: 0}\n");
  EXPECT_THAT([&] { LoadGncSettings(file); },
              ThrowsMessage<InputError>(HasSubstr(file + ": test-heading-p: k_psi = 0 is out of "
                                                         "range (0 < x <= 5)")));
  const ControllerConfig c = ResolveController("test-heading-p", {{"v_scale", 0.5}});
  EXPECT_EQ(c.parameters.values(), (std::vector<double>{0.2, 0.5}));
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
  // With a mission's settings for it: resolved once for the run, and they change the run.
  Mission slow = BuiltinMission("obstacle-free");
  slow.controller_settings["test-heading-p"] = {{"v_scale", 0.5}};
  const SimResult s = RunMission(slow, o);
  EXPECT_TRUE(s.metrics.success) << TerminationName(s.metrics.termination);
  EXPECT_GT(s.metrics.time_s, r.metrics.time_s);
}

}  // namespace
}  // namespace ugv
