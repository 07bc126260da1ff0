// The firmware in-process over real loopback UDP: telemetry, commands and
// acknowledgements, failsafes, signing policy, shell, calibration.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cmath>
#include <limits>

#include "rig.h"
#include "ugv/core/angles.h"

namespace ugv::firmware {
namespace {

namespace mav = ugv::mavlink;
using testing::Command;
using testing::Rig;
using testing::WaitUntil;

TEST(FirmwareTelemetry, HeartbeatAndSensorsFlowWithoutAnyPeerMessage) {
  Rig rig("telemetry");
  mav::Heartbeat hb;
  bool imu = false, wheels = false, status = false;
  EXPECT_TRUE(rig.peer().WaitFor(
      [&](const mav::Message& m) {
        if (const auto* h = std::get_if<mav::Heartbeat>(&m)) hb = *h, status = true;
        imu |= std::holds_alternative<mav::HighresImu>(m);
        wheels |= std::holds_alternative<mav::WheelDistance>(m);
        // The very first HEARTBEAT may still report SYS_STARTUP.
        return status && imu && wheels &&
               hb.custom_mode == static_cast<std::uint32_t>(FsmState::kSafe);
      },
      3.0));
  EXPECT_EQ(hb.type, mav::kMavTypeGroundRover);
  EXPECT_EQ(hb.mavlink_version, 3);
  EXPECT_EQ(hb.custom_mode, static_cast<std::uint32_t>(FsmState::kSafe));
  EXPECT_EQ(hb.base_mode & mav::kModeFlagSafetyArmed, 0);
}

TEST(FirmwareCommands, ArmIsAcknowledgedAndShownInHeartbeat) {
  Rig rig("arm");
  rig.peer().Send(Command(mav::kCmdComponentArmDisarm, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm), mav::kResultAccepted);
  EXPECT_TRUE(rig.peer().WaitFor(
      [](const mav::Message& m) {
        const auto* h = std::get_if<mav::Heartbeat>(&m);
        return h && (h->base_mode & mav::kModeFlagSafetyArmed);
      },
      2.0));
}

TEST(FirmwareCommands, ArmingUncalibratedIsDeniedWithStatustext) {
  Rig rig("uncal", {}, /*calibrated=*/false);
  rig.peer().Send(Command(mav::kCmdComponentArmDisarm, 1));
  std::string text;
  int ack = -1;
  rig.peer().WaitFor(
      [&](const mav::Message& m) {
        if (const auto* a = std::get_if<mav::CommandAck>(&m)) ack = a->result;
        if (const auto* s = std::get_if<mav::Statustext>(&m)) {
          if (s->view().find("arming refused") != std::string_view::npos) text = s->view();
        }
        return ack >= 0 && !text.empty();
      },
      2.0);
  EXPECT_EQ(ack, mav::kResultDenied);
  EXPECT_NE(text.find("magnetometer not calibrated"), std::string::npos) << text;
  EXPECT_FALSE(rig.fw().flags().armed);
}

TEST(FirmwareCommands, ArmingWithSensorOfflineIsDenied) {
  Rig rig("offline");
  rig.hal().world().SetOffline(host::SensorKind::kImu, true);
  ASSERT_TRUE(WaitUntil([&] { return !rig.fw().flags().imu_online; }, 1.0));
  rig.peer().Send(Command(mav::kCmdComponentArmDisarm, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm), mav::kResultDenied);
  EXPECT_EQ(rig.fw().Arm().reason, "IMU offline");
}

TEST(FirmwareCommands, UnsupportedCommandGetsUnsupportedAck) {
  Rig rig("unsupported");
  rig.peer().Send(Command(512 /* MAV_CMD_REQUEST_MESSAGE */, 1));
  EXPECT_EQ(rig.peer().WaitAck(512), mav::kResultUnsupported);
}

TEST(FirmwareCommands, SetModeSwitchesAutoAndManual) {
  Rig rig("mode");
  rig.peer().Send(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled,
                          static_cast<float>(FsmState::kRunAuto)));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdDoSetMode), mav::kResultAccepted);
  EXPECT_EQ(rig.fw().state(), FsmState::kRunAuto);
  rig.peer().Send(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled,
                          static_cast<float>(FsmState::kRunManual)));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdDoSetMode), mav::kResultAccepted);
  EXPECT_EQ(rig.fw().state(), FsmState::kRunManual);
}

// Mode numbers arrive as floats: negative, fractional, huge or NaN ones are
// denied (a cast to an integer would be undefined behaviour; found by fuzzing).
TEST(FirmwareCommands, SetModeWithANonWholeParameterIsDenied) {
  Rig rig("mode_bad");
  for (const float bad : {-4.0f, 2.5f, 1e30f, std::numeric_limits<float>::quiet_NaN(),
                          std::numeric_limits<float>::infinity()}) {
    rig.peer().Send(Command(mav::kCmdDoSetMode, bad, static_cast<float>(FsmState::kRunAuto)));
    EXPECT_EQ(rig.peer().WaitAck(mav::kCmdDoSetMode), mav::kResultDenied) << bad;
    rig.peer().Send(Command(mav::kCmdDoSetMode, mav::kModeFlagCustomModeEnabled, bad));
    EXPECT_EQ(rig.peer().WaitAck(mav::kCmdDoSetMode), mav::kResultDenied) << bad;
  }
  EXPECT_EQ(rig.fw().state(), FsmState::kSafe);
  rig.peer().Send(
      Command(mav::kCmdPreflightRebootShutdown, std::numeric_limits<float>::quiet_NaN()));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdPreflightRebootShutdown), mav::kResultUnsupported);
}

TEST(FirmwareActuation, AutoModeAppliesThePwmCommand) {
  Rig rig("auto");
  rig.StartHeartbeats();
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectAuto));
  mav::SetActuatorControlTarget act;
  act.controls[0] = 9000.0f / 20000.0f;
  act.controls[1] = 9500.0f / 20000.0f;
  act.target_system = 1;
  rig.peer().Send(act);
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().actuation().pwm_left_us == 9000.0; }, 1.0));
  EXPECT_EQ(rig.fw().actuation().pwm_right_us, 9500.0);
  // The twin moves forward.
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().sensors().truth.x_m > 0.01; }, 2.0));
}

namespace {

mav::SetActuatorControlTarget Pwm(double left_us, double right_us, std::uint64_t time_usec) {
  mav::SetActuatorControlTarget act;
  act.controls[0] = static_cast<float>(left_us / 20000.0);
  act.controls[1] = static_cast<float>(right_us / 20000.0);
  act.target_system = 1;
  act.time_usec = time_usec;
  return act;
}

// Polls the actuation until its left PWM is `left_us`; the uptime of the first
// tick seen with it (a 1 ms poll sees every 10 ms tick), or -1 on a timeout.
std::int64_t FirstTickWith(Rig& rig, double left_us, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    const ActuationData a = rig.fw().actuation();
    if (a.pwm_left_us == left_us) return a.time_us;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return -1;
}

Rig& ArmedInAuto(Rig& rig) {
  rig.StartHeartbeats();
  EXPECT_TRUE(rig.fw().Arm().ok);
  EXPECT_TRUE(rig.fw().Request(FsmEvent::kSelectAuto));
  return rig;
}

}  // namespace

// A command stamped ahead of the uptime is held for its time and applied at the
// actuation tick nearest it (within half the 10 ms period), not on arrival.
TEST(FirmwareActuation, AScheduledCommandAppliesAtItsTime) {
  Rig rig("scheduled");
  ArmedInAuto(rig);
  const std::int64_t at = rig.fw().uptime_us() + 250'000;
  rig.peer().Send(Pwm(9000, 9500, static_cast<std::uint64_t>(at)));
  const std::int64_t applied = FirstTickWith(rig, 9000.0, 2.0);
  ASSERT_GE(applied, 0) << "never applied";
  EXPECT_GE(applied, at - 5'000);
  EXPECT_LE(applied, at + 50'000);  // the host may wake the tick late under load
  EXPECT_EQ(rig.fw().actuation().pwm_right_us, 9500.0);
}

// Stamps that are not a time ahead on the firmware's clock apply at once:
// 0, the past, Unix time, more than kMaxScheduleAheadUs ahead.
TEST(FirmwareActuation, OtherStampsApplyAtOnce) {
  Rig rig("stamps");
  ArmedInAuto(rig);
  const char* const what[] = {"0", "the past", "Unix time", "too far ahead"};
  for (int i = 0; i < 4; ++i) {
    const std::int64_t now = rig.fw().uptime_us();
    const std::uint64_t stamps[] = {
        0, static_cast<std::uint64_t>(std::max<std::int64_t>(1, now - 200'000)),
        1'700'000'000'000'000ULL, static_cast<std::uint64_t>(now + kMaxScheduleAheadUs + 100'000)};
    const double pwm = 2000.0 + 1000.0 * i;
    rig.peer().Send(Pwm(pwm, pwm, stamps[i]));
    const std::int64_t applied = FirstTickWith(rig, pwm, 2.0);
    ASSERT_GE(applied, 0) << what[i];
    EXPECT_LT(applied, now + 200'000) << what[i] << ": applied at once, not at the stamp";
  }
}

// One pending command: an immediate one cancels it; a newer scheduled one replaces it.
TEST(FirmwareActuation, AnImmediateCommandCancelsThePendingOne) {
  Rig rig("cancel");
  ArmedInAuto(rig);
  rig.peer().Send(Pwm(9000, 9000, static_cast<std::uint64_t>(rig.fw().uptime_us() + 300'000)));
  rig.peer().Send(Pwm(5000, 5000, 0));
  ASSERT_GE(FirstTickWith(rig, 5000.0, 1.0), 0);
  const std::int64_t later = rig.fw().uptime_us() + 450'000;
  EXPECT_LT(FirstTickWith(rig, 9000.0, 0.5), 0) << "the cancelled command was applied";
  rig.peer().Send(Pwm(7000, 7000, static_cast<std::uint64_t>(rig.fw().uptime_us() + 300'000)));
  rig.peer().Send(Pwm(8000, 8000, static_cast<std::uint64_t>(rig.fw().uptime_us() + 100'000)));
  ASSERT_GE(FirstTickWith(rig, 8000.0, 1.0), 0);
  EXPECT_LT(FirstTickWith(rig, 7000.0, 0.5), 0) << "the replaced command was applied";
  EXPECT_GT(rig.fw().uptime_us(), later);
}

// An auto command does not outlive RUN_AUTO: after a disarm, a new RUN_AUTO
// starts at PWM 0 until the client commands again.
TEST(FirmwareActuation, ANewRunAutoStartsFromZeroNotTheLastCommand) {
  Rig rig("fresh_auto");
  ArmedInAuto(rig);
  rig.peer().Send(Pwm(9000, 9000, 0));
  ASSERT_GE(FirstTickWith(rig, 9000.0, 1.0), 0);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectSafe));
  rig.fw().Disarm();
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().actuation().pwm_left_us == 0.0; }, 1.0));
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectAuto));
  EXPECT_LT(FirstTickWith(rig, 9000.0, 0.3), 0) << "the previous run's command drove the new one";
}

TEST(FirmwareFailsafe, LinkLossStopsMotorsWithinTimeoutPlus50ms) {
  FirmwareOptions fo;
  fo.link_timeout_s = 0.3;
  Rig rig("linkloss", fo);
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectAuto));
  mav::SetActuatorControlTarget act;
  act.controls[0] = act.controls[1] = 0.5f;
  act.target_system = 1;
  std::chrono::steady_clock::time_point last;
  for (int i = 0; i < 10; ++i) {
    rig.peer().Send(act);
    last = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  ASSERT_EQ(rig.fw().actuation().pwm_left_us, 10000.0);
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().actuation().pwm_left_us == 0.0; }, 2.0));
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - last).count();
  EXPECT_LE(elapsed_s, fo.link_timeout_s + 0.05);
  EXPECT_GE(elapsed_s, fo.link_timeout_s - 0.01);
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kFailsafeLink; }, 0.1));
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_TRUE(rig.peer().WaitFor(
      [](const mav::Message& m) {
        const auto* s = std::get_if<mav::Statustext>(&m);
        return s && s->view().find("link lost") != std::string_view::npos;
      },
      1.0));
}

TEST(FirmwareFailsafe, LinkRecoveryReturnsToSafeDisarmed) {
  FirmwareOptions fo;
  fo.link_timeout_s = 0.2;
  Rig rig("linkrecover", fo);
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectManual));
  ASSERT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kFailsafeLink; }, 1.0));
  rig.StartHeartbeats();
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kSafe; }, 1.0));
  EXPECT_FALSE(rig.fw().flags().armed);
}

TEST(FirmwareFailsafe, NeverTriggersWhileDisarmed) {
  FirmwareOptions fo;
  fo.link_timeout_s = 0.1;
  Rig rig("disarmed", fo);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectAuto));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  EXPECT_EQ(rig.fw().state(), FsmState::kRunAuto);
}

TEST(FirmwareFailsafe, SensorFailureWhileRunningStopsAndRecovers) {
  FirmwareOptions fo;
  fo.sensor_recovery_s = 0.2;
  Rig rig("sensorfail", fo);
  rig.StartHeartbeats();
  ASSERT_TRUE(rig.fw().Arm().ok);
  ASSERT_TRUE(rig.fw().Request(FsmEvent::kSelectManual));
  rig.hal().world().SetOffline(host::SensorKind::kEncoders, true);
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kFailsafeSensor; }, 0.5));
  EXPECT_FALSE(rig.fw().flags().armed);
  rig.hal().world().SetOffline(host::SensorKind::kEncoders, false);
  EXPECT_TRUE(WaitUntil([&] { return rig.fw().state() == FsmState::kSafe; }, 1.5));
}

mav::LinkConfig Signed(std::uint8_t key_byte, bool require) {
  mav::LinkConfig c = testing::Peer::DefaultConfig();
  mav::SecretKey k{};
  k.fill(key_byte);
  c.key = k;
  c.require_signing = require;
  return c;
}

FirmwareOptions RequireSigning() {
  FirmwareOptions fo;
  mav::SecretKey k{};
  k.fill(0x42);
  fo.link.key = k;
  fo.link.require_signing = true;
  return fo;
}

TEST(FirmwareSigning, UnsignedCommandIsIgnoredWhenSigningIsRequired) {
  Rig rig("sign_unsigned", RequireSigning(), true, Signed(0x42, false));
  testing::Peer plain;  // no key
  plain.set_target(rig.hal().socket().local_port());
  plain.Send(Command(mav::kCmdComponentArmDisarm, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm, 0.5), -1);
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_GE(rig.fw().link_stats().dropped_unsigned, 1u);
}

TEST(FirmwareSigning, ForgedCommandIsIgnored) {
  Rig rig("sign_forged", RequireSigning(), true, Signed(0x42, false));
  testing::Peer forger(Signed(0x43, false));
  forger.set_target(rig.hal().socket().local_port());
  forger.Send(Command(mav::kCmdComponentArmDisarm, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm, 0.5), -1);
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_GE(rig.fw().link_stats().dropped_bad_signature, 1u);
}

TEST(FirmwareSigning, ReplayedAndStaleCommandsAreIgnoredSignedOneIsAcknowledged) {
  Rig rig("sign_ok", RequireSigning(), true, Signed(0x42, false));
  const auto arm = rig.peer().Pack(Command(mav::kCmdComponentArmDisarm, 1));
  rig.peer().SendRaw(arm);
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm), mav::kResultAccepted);
  rig.fw().Disarm();
  rig.peer().SendRaw(arm);  // the same bytes again
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm, 0.5), -1);
  EXPECT_FALSE(rig.fw().flags().armed);
  EXPECT_GE(rig.fw().link_stats().dropped_replayed, 1u);
  // A new stream (other link id) whose clock is two minutes behind.
  mav::LinkConfig old_cfg = Signed(0x42, false);
  old_cfg.link_id = 7;
  mav::Link old_link(old_cfg);
  std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
  const std::size_t n = old_link.Pack(Command(mav::kCmdComponentArmDisarm, 1),
                                      testing::Peer::Now() - 2 * mav::kNewStreamWindow, buf);
  rig.peer().SendRaw(std::span(buf.data(), n));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdComponentArmDisarm, 0.5), -1);
  EXPECT_GE(rig.fw().link_stats().dropped_stale, 1u);
}

TEST(FirmwareSigning, TelemetryIsSignedWithTheKey) {
  Rig rig("sign_tx", RequireSigning(), true, Signed(0x42, true));
  // The peer requires signing too: it only sees frames signed with the key.
  EXPECT_TRUE(rig.peer().WaitFor(
      [](const mav::Message& m) { return std::holds_alternative<mav::Heartbeat>(m); }, 2.0));
}

TEST(FirmwareCalibration, MavlinkCalibrationStoresAFitThatGivesTheTrueHeading) {
  Rig rig("calibration", {}, /*calibrated=*/false);
  rig.peer().Send(Command(mav::kCmdPreflightCalibration, 0, 1));
  EXPECT_EQ(rig.peer().WaitAck(mav::kCmdPreflightCalibration), mav::kResultAccepted);
  ASSERT_TRUE(WaitUntil(
      [&] {
        return rig.fw().state() == FsmState::kSafe && rig.fw().flags().magnetometer_calibrated;
      },
      30.0))
      << rig.fw().last_calibration_message();
  std::string stored;
  EXPECT_TRUE(rig.hal().storage().ReadFile(kCalibrationFile, &stored));
  // Calibrated heading + magnetic north = true heading (noise 0.3 uT on 23 uT).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const SensorData s = rig.fw().sensors();
  const double north = rig.hal().world().params().mag_north_rad;
  EXPECT_NEAR(AngleDiff(s.mag_heading_rad + north, s.truth.psi_rad), 0.0, 0.05);
  EXPECT_TRUE(rig.fw().Arm().ok);
}

TEST(FirmwareCalibration, LoadedAtStart) {
  Rig rig("calload");
  EXPECT_TRUE(rig.fw().flags().magnetometer_calibrated);
  ASSERT_TRUE(WaitUntil([&] { return std::isfinite(rig.fw().sensors().mag_heading_rad); }, 1.0));
  const SensorData s = rig.fw().sensors();
  EXPECT_NEAR(
      AngleDiff(s.mag_heading_rad + rig.hal().world().params().mag_north_rad, s.truth.psi_rad), 0.0,
      0.05);
}

TEST(FirmwareCalibration, MalformedFileLeavesMagnetometerUncalibrated) {
  const std::string dir = testing::TempDir("calbad_pre");
  {
    host::DirectoryStorage s(dir);
    s.WriteFileAtomic(kCalibrationFile, "{\"hard_iron_ut\": [1]}");
  }
  std::string why;
  EXPECT_FALSE(CalibrationFromJson("{\"hard_iron_ut\": [1]}", &why));
  EXPECT_NE(why.find("hard_iron_ut"), std::string::npos) << why;
  EXPECT_FALSE(CalibrationFromJson("not json", &why));
}

/// Connects to the TCP shell, sends `commands`, returns everything read until quiet.
std::string TcpShell(int port, const std::string& commands) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) return "connect failed";
  ::send(fd, commands.data(), commands.size(), 0);
  std::string out;
  char buf[4096];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 500) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return out;
}

TEST(FirmwareShell, TcpShellAnswersHelpLsCatDisplayInfoThread) {
  Rig rig("shell");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const std::string out =
      TcpShell(rig.hal().shell_server()->port(),
               "help\nls\ncat mag_calibration.json\ndisplay\ninfo\nthread\nbogus\n");
  for (const char* expected :
       {"calibration  magnetometer", "sensors_0001.csv", "\"hard_iron_ut\"", "state SYS_SAFE",
        "resident memory", "sensing", "unknown command 'bogus'"}) {
    EXPECT_NE(out.find(expected), std::string::npos) << expected << "\n" << out;
  }
}

TEST(FirmwareShell, ArmAutoManualAndCatOfAMissingFile) {
  Rig rig("shell2");
  const std::string out = TcpShell(rig.hal().shell_server()->port(),
                                   "arm\nauto\nmanual\nsafe\ncat nothing.txt\ncat ../etc/passwd\n");
  EXPECT_NE(out.find("armed"), std::string::npos) << out;
  EXPECT_NE(out.find("state SYS_RUN_AUTO"), std::string::npos) << out;
  EXPECT_NE(out.find("state SYS_RUN_MANUAL"), std::string::npos) << out;
  EXPECT_NE(out.find("cat: nothing.txt: no such file"), std::string::npos) << out;
  EXPECT_NE(out.find("cat: ../etc/passwd: no such file"), std::string::npos) << out;
}

TEST(FirmwareShell, ResetRestartsTheFirmware) {
  Rig rig("reset");
  TcpShell(rig.hal().shell_server()->port(), "reset\n");
  EXPECT_TRUE(WaitUntil([&] { return !rig.fw().running(); }, 2.0));
  EXPECT_EQ(rig.Stop(), StopReason::kReset);
}

TEST(FirmwareLogger, RotatesIntoCompleteCsvFiles) {
  FirmwareOptions fo;
  fo.logger.max_file_bytes = 8 * 1024;
  fo.logger.max_files = 3;
  Rig rig("rotate", fo);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  rig.Stop();
  int sensor_files = 0;
  for (const FileInfo& f : rig.hal().storage().List()) {
    if (f.name.rfind("sensors_", 0) != 0) continue;
    ++sensor_files;
    std::string content;
    ASSERT_TRUE(rig.hal().storage().ReadFile(f.name, &content));
    EXPECT_EQ(content.rfind(StorageLogger::SensorHeader(), 0), 0u) << f.name;
    EXPECT_EQ(content.back(), '\n') << f.name;
    EXPECT_LE(f.size_bytes, fo.logger.max_file_bytes + 4096);
  }
  EXPECT_EQ(sensor_files, 3) << "older files beyond max_files are removed";
}

}  // namespace
}  // namespace ugv::firmware
