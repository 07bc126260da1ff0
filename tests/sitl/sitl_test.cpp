// End-to-end software-in-the-loop: ugv-firmware on the twin and ugv-companion
// as separate processes over loopback UDP, driven through `ugv sitl`.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../cli/cli_util.h"

namespace {

namespace fs = std::filesystem;

nlohmann::json RunSitl(const std::string& args, const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / (name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv sitl --json --no-plots --out " +
                          dir.string() + " " + args + " > " + dir.string() + ".json 2> " +
                          dir.string() + ".err";
  std::system(cmd.c_str());
  std::ifstream in(dir.string() + ".json");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "no JSON from `" << cmd << "`: " << e.what();
  }
  return j;
}

TEST(Sitl, RealMissionWithSmcReachesTheGoalWithAnAccurateEkf) {
  const nlohmann::json j = RunSitl("--mission real --controller smc", "sitl_real");
  ASSERT_TRUE(j.contains("success")) << j.dump();
  EXPECT_TRUE(j["success"].get<bool>()) << j.dump();
  EXPECT_EQ(j["termination"], "goal");
  // The goal test runs on the EKF's estimate (tolerance 0.1 m), so the true pose ends
  // within the tolerance plus the estimate's error: allow 0.05 m for it.
  ASSERT_TRUE(j["final_distance_m"].is_number()) << j.dump();
  EXPECT_LT(j["final_distance_m"].get<double>(), 0.15) << j.dump();
  ASSERT_TRUE(j["ekf_rms_position_error_m"].is_number());
  EXPECT_LT(j["ekf_rms_position_error_m"].get<double>(), 0.10);
  EXPECT_LT(j["time_to_goal_s"].get<double>(), 30.0);
  EXPECT_TRUE(j["firmware_stopped_cleanly"].get<bool>());
  EXPECT_TRUE(
      j["calibrated_magnetometer"].get<bool>());  // fresh storage: the companion calibrates first
}

TEST(Sitl, KillingTheCompanionMidMissionTriggersTheFirmwareFailsafe) {
  // Calibration takes ~2 s and the mission ~7 s after it, so at 9 s the robot is driving.
  const nlohmann::json j =
      RunSitl("--mission real --controller smc --kill-companion-after 9", "sitl_kill");
  ASSERT_TRUE(j.contains("failsafe")) << j.dump();
  EXPECT_EQ(j["termination"], "companion-killed");
  const auto& f = j["failsafe"];
  EXPECT_TRUE(f["failsafe_state_seen"].get<bool>()) << j.dump();
  EXPECT_TRUE(f["motors_stopped"].get<bool>()) << j.dump();
  // T = 0.5 s link timeout + 50 ms is the firmware's own bound (checked in process by
  // FirmwareFailsafe.LinkLossStopsMotorsWithinTimeoutPlus50ms). Across processes the stop
  // is seen in SERVO_OUTPUT_RAW, which the firmware sends at 10 Hz (every fifth 50 Hz
  // telemetry tick): up to 0.1 s after it happened (seen at 0.587 s). So T + 50 ms + 0.1 s.
  EXPECT_LT(f["motors_stopped_after_kill_s"].get<double>(), 0.65);
  EXPECT_NE(f["statustext"].get<std::string>().find("FAILSAFE"), std::string::npos);
}

TEST(Sitl, AFailedMissionExits3WithOneLineSayingSo) {
  // Feasible on paper (1.41 m at 0.45 m/s is 3.1 s), too short for the robot.
  const fs::path dir = fs::path(::testing::TempDir()) / ("sitl_fail_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "short.yaml") << "version: 1\nname: short\nstart: {x_m: 0, y_m: 0}\n"
                                       "goal: {x_m: 1, y_m: -1}\ntimeout_s: 3.5\n";
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv sitl --no-plots --mission " +
                          (dir / "short.yaml").string() + " --out " + (dir / "out").string() +
                          " > " + (dir / "stdout").string() + " 2> " + (dir / "stderr").string();
  const int raw = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 3);
  std::ifstream in(dir / "stderr");
  std::stringstream text;
  text << in.rdbuf();
  const std::string err = text.str();
  EXPECT_NE(err.find("ugv sitl: mission failed: 'timeout'"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(Sitl, SigtermStopsBothProcessesAndExits143) {
  using namespace ugv::testing_cli;
  const fs::path dir = Scratch("sitl_sigterm");
  const fs::path out = dir / "out";
  UgvProcess p({"sitl", "--no-plots", "--mission", "real", "--out", out.string()}, dir);
  // The companion logs once it runs; the mission is then under way.
  ASSERT_TRUE(WaitFor(
      [&] { return fs::exists(out / "companion.log") && fs::file_size(out / "companion.log") > 0; },
      60.0));
  ASSERT_EQ(kill(p.pid(), SIGTERM), 0);
  EXPECT_EQ(p.Wait(30.0), 143) << p.err();
  EXPECT_NE(p.err().find("ugv sitl: interrupted"), std::string::npos) << p.err();
  // No ugv-firmware or ugv-companion of this run is left behind.
  // (The pattern does not match its own shell's command line.)
  const std::string probe = "pgrep -f 'ugv-(firmware|companion).*" + out.string() + "' >/dev/null";
  EXPECT_NE(std::system(probe.c_str()), 0);
}

}  // namespace
