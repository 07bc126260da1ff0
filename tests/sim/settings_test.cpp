// A settings file is read once and resolved into typed values (a controller with
// every parameter, the APF gains), equal to the defaults the controllers had before
// their parameter tables (the values below are those of the former headers).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_temp.h"
#include "ugv/control/pid.h"
#include "ugv/control/smc.h"
#include "ugv/control/smc_robust.h"
#include "ugv/core/error.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"

namespace ugv {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path p = test::TempPath(name);
  std::ofstream(p) << text;
  return p.string();
}

// The defaults of the former smc.h, pid.h, smc_robust.h and controller.h, by name.
const std::map<std::string, NamedValues>& FormerDefaults() {
  static const std::map<std::string, NamedValues> d = [] {
    const NamedValues actuation = {
        {"v_min", 0.0}, {"v_max", 0.45}, {"omega_max", 0.10}, {"pwm_scale_us", 20000.0}};
    NamedValues smc = {{"q1", 0.90},
                       {"p1", 0.77},
                       {"eps1", 0.30},
                       {"q2", 0.01},
                       {"p2", 0.50},
                       {"eps2", 0.90},
                       {"sample_time_s", 0.1},
                       {"min_denominator", 1e-3},
                       {"pwm_limit_us", 20000.0}};
    smc.insert(actuation.begin(), actuation.end());
    NamedValues listing = smc;
    listing["p1"] = 0.7;
    NamedValues pid = {{"k_ff", 1.0},         {"speed_kp", 0.8},      {"speed_ki", 1.0},
                       {"speed_kd", 0.0},     {"speed_tau_d_s", 0.2}, {"heading_kp", 0.35},
                       {"heading_ki", 0.02},  {"heading_kd", 0.05},   {"heading_tau_d_s", 0.2},
                       {"sample_time_s", 0.1}};
    pid.insert(actuation.begin(), actuation.end());
    const NamedValues robust = {{"q1", 1.0},
                                {"p1", 0.05},
                                {"eps1", 0.05},
                                {"q2", 1.0},
                                {"p2", 0.4},
                                {"eps2", 0.3},
                                {"k_y", 10.0},
                                {"min_denominator", 0.2},
                                {"v_ref_scale", 0.5},
                                {"v_min_m_s", 0.0},
                                {"v_max_m_s", 0.30},
                                {"omega_max_rad_s", 1.5},
                                {"lead_max_m", 0.3},
                                {"turn_enter_rad", 1.0},
                                {"turn_exit_rad", 0.25},
                                {"turn_gain", 2.0},
                                {"turn_rate_max_rad_s", 1.2},
                                {"track_width_m", 0.18},
                                {"speed_per_duty_m_s", 0.64},
                                {"dead_zone_us", 3200.0},
                                {"dead_zone_blend_m_s", 0.02},
                                {"track_kp", 0.5},
                                {"track_ki", 3.0},
                                {"track_integral_max", 0.25},
                                {"duty_max", 0.6},
                                {"pwm_period_us", 20000.0},
                                {"sample_time_s", 0.1}};
    return std::map<std::string, NamedValues>{
        {"smc", smc}, {"smc-listing", listing}, {"pid", pid}, {"smc-robust", robust}};
  }();
  return d;
}

const NamedValues kFormerApfDefaults = {
    {"k_att", 1.0},      {"d_m", 1.0},       {"eta", 0.2}, {"rho0_m", 0.8},
    {"v_max_m_s", 0.45}, {"theta_rad", 1.0}, {"h", 2.0},   {"min_distance_m", 0.02}};

TEST(TypedSettings, AFileWithoutOverridesResolvesToTheFormerDefaults) {
  for (const auto& [name, defaults] : FormerDefaults()) {
    const std::string path =
        WriteTemp("plain_" + name + ".yaml", "version: 1\ncontroller: " + name + "\n");
    const GncSettings file = LoadGncSettings(path);  // read and checked once
    const Mission m = ApplyGncSettings(BuiltinMission("obstacles"), file, path);
    const GncConfig c = ResolveGnc(m, file.controller);
    EXPECT_EQ(c.controller.controller, name);
    EXPECT_EQ(c.controller.parameters.ToMap(), defaults) << name;  // exact, by name
    EXPECT_EQ(c.controller.parameters.table().Names().size(), defaults.size()) << name;
    EXPECT_EQ(ApfSettings(c.apf), kFormerApfDefaults) << name;
  }
}

TEST(TypedSettings, TheParameterStructsDefaultToTheirTables) {
  const auto values = [](const auto& table, const auto& params) {
    return table.table()->ToMap(table.ValuesOf(params));
  };
  EXPECT_EQ(values(SmcParameterTable(SmcVariant::kEquation), SmcEquationPreset()),
            FormerDefaults().at("smc"));
  EXPECT_EQ(values(SmcParameterTable(SmcVariant::kListing), SmcListingPreset()),
            FormerDefaults().at("smc-listing"));
  EXPECT_EQ(values(PidParameterTable(), PidParams{}), FormerDefaults().at("pid"));
  EXPECT_EQ(values(SmcRobustParameterTable(), SmcRobustParams{}),
            FormerDefaults().at("smc-robust"));
  EXPECT_EQ(ApfSettings(ApfParams{}), kFormerApfDefaults);
  EXPECT_EQ(SmcListingPreset().variant, SmcVariant::kListing);
  EXPECT_EQ(SmcEquationPreset(0.05).sample_time_s, 0.05);
}

TEST(TypedSettings, OverridesOfTheFileAndTheMissionResolveKeyByKey) {
  const std::string path = WriteTemp(
      "robust_over.yaml",
      "version: 1\ncontroller: smc-robust\ncontroller_settings: {q1: 2.5}\napf: {eta: 0.3}\n");
  Mission m = BuiltinMission("real");
  m.sample_time_s = 0.05;
  m.controller_settings["smc-robust"] = {{"q1", 1.5}, {"k_y", 4.0}};
  const GncConfig c = ResolveGnc(ApplyGncSettings(m, LoadGncSettings(path), path), "smc-robust");
  EXPECT_EQ(c.controller.parameters.At("q1"), 2.5);              // the file over the mission
  EXPECT_EQ(c.controller.parameters.At("k_y"), 4.0);             // the mission over the default
  EXPECT_EQ(c.controller.parameters.At("p1"), 0.05);             // the default
  EXPECT_EQ(c.controller.parameters.At("sample_time_s"), 0.05);  // the mission's loop
  EXPECT_EQ(c.apf.eta, 0.3);
  EXPECT_EQ(c.apf.k_att, 1.0);
}

TEST(TypedSettings, ErrorsNameTheFileTheControllerAndTheKnownNames) {
  const std::string unknown = WriteTemp(
      "unknown_key.yaml", "version: 1\ncontroller: pid\ncontroller_settings: {speed_kq: 1}\n");
  EXPECT_THAT([&] { LoadGncSettings(unknown); },
              ThrowsMessage<InputError>(HasSubstr(
                  unknown + ": pid: unknown setting 'speed_kq' (known: k_ff, speed_kp, ")));
  const std::string range =
      WriteTemp("range.yaml", "version: 1\ncontroller: pid\ncontroller_settings: {speed_kp: -1}\n");
  EXPECT_THAT(
      [&] { LoadGncSettings(range); },
      ThrowsMessage<InputError>(HasSubstr(range + ": pid: speed_kp = -1 is out of range (>= 0)")));
  const std::string relation = WriteTemp(
      "relation.yaml", "version: 1\ncontroller: smc\ncontroller_settings: {v_max: -0.1}\n");
  EXPECT_THAT([&] { LoadGncSettings(relation); },
              ThrowsMessage<InputError>(
                  HasSubstr(relation + ": smc: v_max = -0.1 is out of range (> v_min)")));
  const std::string apf =
      WriteTemp("apf.yaml", "version: 1\ncontroller: smc\napf: {min_distance_m: 0.9}\n");
  EXPECT_THAT([&] { LoadGncSettings(apf); },
              ThrowsMessage<InputError>(
                  HasSubstr(apf + ": apf: min_distance_m = 0.9 is out of range (< rho0_m)")));
  Mission m = BuiltinMission("real");
  m.controller_settings["smc"] = {{"eps1", 1.5}};
  EXPECT_THAT([&] { ValidateMission(m, "m.yaml"); },
              ThrowsMessage<InputError>(
                  HasSubstr("m.yaml: controllers: smc: eps1 = 1.5 is out of range (0 < x < 1)")));
}

}  // namespace
}  // namespace ugv
