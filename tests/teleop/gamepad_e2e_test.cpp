// `ugv teleop --gamepad-events` end to end (docs/firmware.md, "Driving with a
// gamepad"): recorded pad streams (tests/teleop/data/*.evemu) through the real
// `ugv` and the real `ugv-firmware` on the twin, over loopback UDP.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "process.h"
#include "ugv/model/twin.h"
#include "ugv/teleop/stick.h"

namespace ugv::teleop_test {
namespace {

using ::testing::HasSubstr;

const std::string kData = std::string(UGV_SOURCE_DIR) + "/tests/teleop/data/";

std::vector<std::string> GamepadArgs(int gcs_port, int fw_port, const std::string& events) {
  return {std::string(UGV_BIN_DIR) + "/ugv",
          "teleop",
          "--udp-local",
          "127.0.0.1:" + std::to_string(gcs_port),
          "--udp-remote",
          "127.0.0.1:" + std::to_string(fw_port),
          "--gamepad-events",
          kData + events,
          "--json"};
}

// The recording's stick profile (xbox_drive.evemu, mapping config/gamepads/xbox.yaml)
// on the twin stepped directly: the path the firmware should drive.
Pose2 ExpectedEndOfDrive() {
  DevastatorTwin twin(LoadTwinParams(DefaultTwinParamsPath()), 1);
  twin.Reset();
  // Half right on ABS_RX (16384 of 32767.5): u = (0.5 - 0.08) / 0.92, shaped with
  // expo 0.3, times turn_limit 0.7 -> 244 of 1000.
  const double u = (16384.0 / 32767.5 - 0.08) / 0.92;
  const int steer = static_cast<int>(std::lround(1000 * 0.7 * (0.7 * u + 0.3 * u * u * u)));
  const std::pair<double, double> ahead = teleop::StickToPwm({1000, 0});
  const std::pair<double, double> right = teleop::StickToPwm({1000, steer});
  constexpr double kDt = 0.01;
  for (int k = 0; k < 200; ++k) twin.Step(ahead.first, ahead.second, kDt);  // 2.0 .. 4.0 s
  for (int k = 0; k < 100; ++k) twin.Step(right.first, right.second, kDt);  // 4.0 .. 5.0 s
  for (int k = 0; k < 100; ++k) twin.Step(0.0, 0.0, kDt);                   // coasting to rest
  return twin.truth().pose;
}

// The final pose in the frame of the start pose.
Pose2 Relative(const nlohmann::json& start, const nlohmann::json& end) {
  const double x0 = start["x_m"], y0 = start["y_m"], p0 = start["psi_rad"];
  const double dx = end["x_m"].get<double>() - x0, dy = end["y_m"].get<double>() - y0;
  return {std::cos(p0) * dx + std::sin(p0) * dy, -std::sin(p0) * dx + std::cos(p0) * dy,
          std::remainder(end["psi_rad"].get<double>() - p0, 2 * M_PI)};
}

TEST(GamepadEndToEnd, ARecordedStreamDrivesTheTwinAlongTheKnownPath) {
  const fs::path dir = ScratchDir("gamepad_drive");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  ASSERT_TRUE(fw.child.started());
  Child teleop(GamepadArgs(gcs_port, fw_port, "xbox_drive.evemu"), dir / "teleop.out",
               dir / "teleop.err", "/dev/null");
  ASSERT_EQ(teleop.Wait(30.0), 0) << Slurp(dir / "teleop.err");
  const auto j = nlohmann::json::parse(Slurp(dir / "teleop.out"));
  EXPECT_EQ(j["ended_by"], "stop button");
  EXPECT_EQ(j["gamepad"], "Microsoft X-Box 360 pad");
  EXPECT_EQ(j["engagements"], 1);
  EXPECT_FALSE(j["armed"].get<bool>());
  EXPECT_EQ(j["state"], "SYS_SAFE");
  EXPECT_FALSE(j["failsafe_seen"].get<bool>());
  ASSERT_TRUE(j["truth"].get<bool>());
  const Pose2 got = Relative(j["start_pose"], j["final_pose"]);
  const Pose2 want = ExpectedEndOfDrive();
  std::printf(
      "[ measured ] end pose (%.4f, %.4f) m, %.4f rad; twin stepped directly (%.4f, %.4f) "
      "m, %.4f rad\n",
      got.x_m, got.y_m, got.psi_rad, want.x_m, want.y_m, want.psi_rad);
  EXPECT_GT(want.x_m, 0.5) << "the profile drives";
  EXPECT_LT(want.psi_rad, -0.2) << "and turns right";
  // Stick events replayed in real time on the host, against the twin stepped
  // exactly: measured equal to 0.1 mm and 0.1 mrad (the firmware's 10 ms actuation
  // ticks take the stick changes at the same ticks). 5 cm and 0.05 rad leave room
  // for a busy host's late event (one tick is 3 mm at full speed); a wrong
  // inversion, axis or mix fails by tenths.
  EXPECT_NEAR(got.x_m, want.x_m, 0.05);
  EXPECT_NEAR(got.y_m, want.y_m, 0.05);
  EXPECT_NEAR(got.psi_rad, want.psi_rad, 0.05);
}

TEST(GamepadEndToEnd, ThePadRemovedMidDriveGivesPwm0WithinTheLinkTimeout) {
  const fs::path dir = ScratchDir("gamepad_removed");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  constexpr double kLinkTimeout_s = 0.5;
  FirmwareProcess fw(dir, fw_port, gcs_port, kLinkTimeout_s);
  Child teleop(GamepadArgs(gcs_port, fw_port, "xbox_removed.evemu"), dir / "teleop.out",
               dir / "teleop.err", "/dev/null");
  ASSERT_EQ(teleop.Wait(30.0), 0) << Slurp(dir / "teleop.err");
  const auto j = nlohmann::json::parse(Slurp(dir / "teleop.out"));
  EXPECT_EQ(j["ended_by"], "recording ended");
  EXPECT_EQ(j["stopped_by_removal"], 1);
  EXPECT_THAT(Slurp(dir / "teleop.err"), HasSubstr("gamepad gone: stopped and disarmed"));
  // The firmware's log: full PWM from the stick at 2.0 s until the removal at 3.0 s,
  // then 0, and the stop sequence's SYS_SAFE (not the link-loss failsafe).
  ASSERT_EQ(fw.Stop(), 0);
  const auto rows = ReadActuationLog(dir / "storage");
  const auto first = std::find_if(rows.begin(), rows.end(), [](const ActuationRow& r) {
    return r.state == "SYS_RUN_MANUAL" && r.pwm_left_us > 11000;
  });
  ASSERT_NE(first, rows.end());
  const auto zero = std::find_if(first, rows.end(), [](const ActuationRow& r) {
    return r.pwm_left_us == 0.0 && r.pwm_right_us == 0.0;
  });
  ASSERT_NE(zero, rows.end());
  const double driven_s = zero->time_s - first->time_s;
  std::printf("[ measured ] full PWM for %.3f s (stick at 2.0 s, removal at 3.0 s), then 0\n",
              driven_s);
  EXPECT_GT(driven_s, 0.8);
  EXPECT_LT(driven_s, 1.0 + kLinkTimeout_s) << "PWM 0 within the link timeout of the removal";
  EXPECT_EQ(std::count_if(rows.begin(), rows.end(),
                          [](const ActuationRow& r) { return r.state == "SYS_FAILSAFE_LINK"; }),
            0);
  EXPECT_EQ(rows.back().state, "SYS_SAFE");
  EXPECT_EQ(rows.back().armed, 0);
}

TEST(GamepadEndToEnd, ABadMappingIsAOneLineErrorBeforeTheFirmwareIsAsked) {
  const fs::path dir = ScratchDir("gamepad_badmap");
  std::ofstream(dir / "map.yaml") << "name: x\nforward: {axis: ABS_Y}\n";
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  auto args = GamepadArgs(gcs_port, fw_port, "xbox_drive.evemu");
  args.insert(args.end(), {"--gamepad-map", (dir / "map.yaml").string()});
  Child teleop(args, dir / "teleop.out", dir / "teleop.err", "/dev/null");
  EXPECT_EQ(teleop.Wait(10.0), 1);
  const std::string err = Slurp(dir / "teleop.err");
  EXPECT_THAT(
      err, HasSubstr("ugv teleop: error: " + (dir / "map.yaml").string() + ": missing key 'turn'"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
}  // namespace ugv::teleop_test
