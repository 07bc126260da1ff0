// Bad values that parse: numbers out of any plausible range, settings that
// contradict the mission, lists with holes or repeats, sets whose memory must not
// grow with their size. Each case gives one error line naming the key (with its
// line) or the flag, and the documented exit status (docs/cli.md).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace ugv::testing_cli;

void Write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

TEST(BadValues, UncertaintyBeyondAnyRobotIsRefusedNamingTheKeyAndLine) {
  const fs::path dir = Scratch("uncertainty");
  const std::string head = "version: 1\nmotor_gain_fraction: 0.1\n";
  struct Case {
    std::string line, expected;
  };
  const Case cases[] = {
      {"wheel_speed_noise_rad_s: 1.7e308\n",
       "(line 3): wheel_speed_noise_rad_s = 1.7e+308 is out of range (0 <= x <= 100)"},
      {"dead_zone_us: [0, 1e9]\n", "(line 3): dead_zone_us = 1e+09 is out of range"},
      {"track_width_scale: [1, 40]\n", "(line 3): track_width_scale = 40 is out of range"},
      {"friction_scale: [-1, 1]\n", "(line 3): friction_scale = -1 is out of range (0 < x <= 10)"},
  };
  for (const Case& c : cases) {
    const fs::path file = dir / "u.yaml";
    Write(file, head + c.line);
    const Result r =
        RunUgv("montecarlo --mission obstacle-free --runs 2 --uncertainty " + file.string());
    EXPECT_EQ(r.status, 1) << c.line << r.err;
    EXPECT_THAT(r.err, HasSubstr(file.string() + " " + c.expected)) << c.line;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_THAT(r.out, Not(HasSubstr("plant fault")));
  }
  // The shipped default stays within the bounds.
  const Result ok = RunUgv("montecarlo --mission obstacle-free --runs 2 --uncertainty " +
                           std::string(UGV_SOURCE_DIR) + "/config/missions/uncertainty.yaml");
  EXPECT_EQ(ok.status, 0) << ok.err;
}

TEST(BadValues, ControllerSampleTimeThatContradictsTheMissionIsRefused) {
  const fs::path dir = Scratch("sample_time");
  const fs::path settings = dir / "settings.yaml";
  Write(settings,
        "version: 1\ncontroller: smc\ncontroller_settings: {sample_time_s: 0.05}\napf: {}\n");
  const Result r = RunUgv("simulate --mission obstacle-free --settings " + settings.string());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("sample_time_s = 0.05 s differs from the control loop's sample "
                               "time 0.1 s"));
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  // The mission's own value, given again, is no contradiction.
  Write(settings,
        "version: 1\ncontroller: smc\ncontroller_settings: {sample_time_s: 0.1}\napf: {}\n");
  EXPECT_EQ(RunUgv("simulate --mission obstacle-free --settings " + settings.string()).status, 0);
}

TEST(BadValues, ReplayControllerRefusesAnImplausibleInputNamingTheLine) {
  const fs::path dir = Scratch("replay");
  const fs::path in = dir / "in.csv", out = dir / "out.csv";
  Write(in,
        "x_m,y_m,psi_rad,v_m_s,omega_rad_s,vx_world_m_s,vy_world_m_s,v_ref_m_s,psi_ref_rad\n"
        "0,0,0,0,0,0,0,0.3,0.1\n"
        "0,0,0,1e300,0,0,0,0.3,0.1\n");
  const Result r =
      RunUgv("replay-controller --controller smc --in " + in.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--in " + in.string() +
                               " (line 3): v_m_s = 1e+300 is out of range (|v_m_s| <= 100 m/s)"));
  EXPECT_FALSE(fs::exists(out));
}

TEST(BadValues, ListsWithAnEmptyOrRepeatedItemAreRefused) {
  Result r = RunUgv("compare --mission obstacle-free --controllers smc,smc");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--controllers: 'smc' is listed twice"));
  r = RunUgv("compare --mission obstacle-free --controllers smc,,pid");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--controllers: item 2 of 'smc,,pid' is empty"));
  EXPECT_EQ(r.out, "");
  r = RunUgv("identify --data x.csv --inputs u, --outputs y --ts 1 --out m.json");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--inputs: item 2 of 'u,' is empty"));
}

TEST(BadValues, TuneBoundErrorsNameTheLineOnce) {
  const fs::path dir = Scratch("bounds");
  const fs::path bounds = dir / "bounds.yaml";
  Write(bounds, "version: 1\ncontrollers:\n  smc:\n    v_max: {lo: 0.3, hi: abc}\n");
  const Result r = RunUgv(
      "tune --controller smc --mission obstacle-free --runs 2 "
      "--generations 1 --bounds " +
      bounds.string() + " --out " + (dir / "out.yaml").string());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("smc: v_max (line 4): 'hi': expected a number, got 'abc'"));
  EXPECT_THAT(r.err, Not(HasSubstr("(line 4) (line 4)")));
  Write(bounds, "version: 1\ncontrollers:\n  smc:\n    v_max: 0.4\n");
  const Result s = RunUgv(
      "tune --controller smc --mission obstacle-free --runs 2 "
      "--generations 1 --bounds " +
      bounds.string() + " --out " + (dir / "out.yaml").string());
  EXPECT_EQ(s.status, 1) << s.err;
  EXPECT_THAT(s.err, HasSubstr("smc: v_max (line 4): expected {lo: ..., hi: ...[, log: true]}"));
}

// The peak memory (kB) of `ugv ARGS`, from the kernel's accounting of the child.
long PeakKb(const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv " + args + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage use{};
  wait4(pid, &status, 0, &use);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << args;
  return use.ru_maxrss;
}

TEST(BadValues, MissionSetMemoryDoesNotGrowWithItsSize) {
  if (kAddressSanitizer) GTEST_SKIP() << "peak memory is the sanitizer's, not the program's";
  // Each run's time series is dropped once reported: 100x the missions may not take
  // much more than 1x (the metrics of a run are a few hundred bytes; a time series 240 kB).
  const long small = PeakKb("simulate --mission random-obstacles:20 --controller pid");
  const long large = PeakKb("simulate --mission random-obstacles:2000 --controller pid");
  EXPECT_LT(large, small + 20 * 1024) << small << " kB for 20 missions, " << large << " for 2000";
}

}  // namespace
