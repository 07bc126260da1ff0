// The settings YAML of `ugv tune` as simulate and tune read it from the command line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using namespace ugv::testing_cli;

fs::path Write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

nlohmann::json Json(const Result& r) {
  EXPECT_EQ(r.status, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST(SettingsFile, SimulateRunsTheMissionWithTheFilesControllerAndGains) {
  const fs::path dir = Scratch("settings_simulate");
  const fs::path settings = Write(dir / "tuned.yaml",
                                  "version: 1\ncontroller: pid\n"
                                  "controller_settings: {heading_kp: 0.6}\n"
                                  "apf: {v_max_m_s: 0.25, theta_rad: 0.8}\n");
  // The same mission written out with those values, run with --controller pid.
  const fs::path mission = Write(dir / "obstacle-free.yaml",
                                 "version: 1\nname: obstacle-free\n"
                                 "start: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\ntimeout_s: 30\n"
                                 "apf: {v_max_m_s: 0.25, theta_rad: 0.8}\n"
                                 "controllers: {pid: {heading_kp: 0.6}}\n");
  const nlohmann::json with = Json(RunUgv(
      "simulate --mission obstacle-free --plant twin --json --settings " + settings.string()));
  const nlohmann::json expected =
      Json(RunUgv("simulate --controller pid --plant twin --json --mission " + mission.string()));
  const nlohmann::json without =
      Json(RunUgv("simulate --mission obstacle-free --plant twin --json"));
  EXPECT_EQ(with["controller"], "pid");
  EXPECT_EQ(with, expected);
  EXPECT_NE(with.at("elapsed_s"), without.at("elapsed_s"));  // the file changed the run
}

TEST(SettingsFile, AnotherControllerThanTheFilesIsRefused) {
  const fs::path dir = Scratch("settings_conflict");
  const fs::path settings =
      Write(dir / "pid.yaml", "version: 1\ncontroller: pid\ncontroller_settings: {}\n");
  const Result r =
      RunUgv("simulate --mission real --controller smc --settings " + settings.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("is for controller 'pid'"));
}

TEST(SettingsFile, ABadSettingNamesTheFileTheControllerAndTheKnownNames) {
  const fs::path dir = Scratch("settings_bad_key");
  const fs::path settings =
      Write(dir / "bad.yaml", "version: 1\ncontroller: smc\ncontroller_settings: {q9: 1}\n");
  for (const char* command : {"simulate", "compare", "montecarlo --runs 1"}) {
    const Result r =
        RunUgv(std::string(command) + " --mission real --settings " + settings.string());
    EXPECT_EQ(r.status, 1) << command;
    EXPECT_THAT(r.err, HasSubstr("--settings: " + settings.string() +
                                 ": smc: unknown setting 'q9' (known: q1, p1, eps1, q2, p2, eps2, "
                                 "sample_time_s, min_denominator, v_min, v_max, omega_max, "
                                 "pwm_scale_us, pwm_limit_us)"))
        << command;
  }
  const fs::path range =
      Write(dir / "range.yaml", "version: 1\ncontroller: pid\ncontroller_settings: {k_ff: -1}\n");
  const Result r = RunUgv("simulate --mission real --settings " + range.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr(range.string() + ": pid: k_ff = -1 is out of range (>= 0)"));
}

TEST(SettingsFile, TuneRefusesBadBoundsBeforeRunning) {
  const fs::path dir = Scratch("tune_bounds");
  const fs::path bounds =
      Write(dir / "bounds.yaml", "version: 1\ncontrollers: {smc: {q1: {lo: 3, hi: 1}}}\n");
  const Result r = RunUgv("tune --mission real --bounds " + bounds.string() + " --out " +
                          (dir / "out.yaml").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("q1"));
  EXPECT_THAT(r.err, HasSubstr("lo = 3 > hi = 1"));
  EXPECT_FALSE(fs::exists(dir / "out.yaml"));
}

}  // namespace
