// `ugv teleop` end to end: the real CLI against the real ugv-firmware on
// loopback UDP, driven by scripted input, killed mid-drive (failsafe), and
// driven through a real terminal (tmux).

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "process.h"
#include "ugv/mavlink/link.h"

namespace {

using namespace ugv::teleop_test;
namespace mav = ugv::mavlink;
using ::testing::HasSubstr;

std::string Ugv() { return std::string(UGV_BIN_DIR) + "/ugv"; }

/// The shell port the firmware printed ("shell tcp 127.0.0.1:PORT"), or 0.
int ShellPort(const std::string& firmware_err) {
  const std::string tag = "shell tcp 127.0.0.1:";
  const std::size_t at = firmware_err.find(tag);
  if (at == std::string::npos) return 0;
  return std::atoi(firmware_err.c_str() + at + tag.size());
}

/// The track speeds of a status line ("wheels L +0.135 R +0.063 m/s").
bool WheelSpeeds(const std::string& line, double* left_m_s, double* right_m_s) {
  const std::size_t at = line.find("wheels L ");
  return at != std::string::npos &&
         std::sscanf(line.c_str() + at, "wheels L %lf R %lf", left_m_s, right_m_s) == 2;
}

std::vector<std::string> TeleopArgs(int gcs_port, int fw_port, bool json) {
  std::vector<std::string> a = {Ugv(),          "teleop",
                                "--udp-local",  "127.0.0.1:" + std::to_string(gcs_port),
                                "--udp-remote", "127.0.0.1:" + std::to_string(fw_port)};
  if (json) a.push_back("--json");
  return a;
}

constexpr const char* kRunManual = "SYS_RUN_MANUAL";
constexpr const char* kSafe = "SYS_SAFE";
constexpr const char* kFailsafeLink = "SYS_FAILSAFE_LINK";
constexpr std::uint32_t kFailsafeLinkMode = 6;  // HEARTBEAT custom_mode

// Scripted input: four forward presses (stick 800 -> PWM 9600 µs on both
// tracks), 2.5 s of driving, space, 1 s standing, q. The storage starts empty,
// so teleop must first run the magnetometer calibration (arming requires it).
TEST(TeleopEndToEnd, ScriptedDriveMovesForwardStopsAndDisarms) {
  const fs::path dir = ScratchDir("scripted");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  ASSERT_TRUE(fw.child.started());
  std::ofstream(dir / "keys.txt") << "wwww" << std::string(25, '.') << " " << std::string(10, '.')
                                  << "q";
  Child teleop(TeleopArgs(gcs_port, fw_port, true), dir / "teleop.out", dir / "teleop.err",
               (dir / "keys.txt").string());
  const int status = teleop.Wait(40.0);
  const std::string err = Slurp(dir / "teleop.err");
  ASSERT_EQ(status, 0) << err;
  EXPECT_THAT(err, HasSubstr("calibration done"));

  const auto j = nlohmann::json::parse(Slurp(dir / "teleop.out"));
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_TRUE(j["calibrated_magnetometer"].get<bool>());
  EXPECT_EQ(j["keys"].get<int>(), 6);  // w w w w space q
  std::printf("[ measured ] forward %.3f m, path %.3f m, max speed %.3f m/s\n",
              j["forward_m"].get<double>(), j["distance_m"].get<double>(),
              j["max_speed_m_s"].get<double>());
  EXPECT_GT(j["forward_m"].get<double>(), 0.1) << j.dump();
  EXPECT_LE(j["distance_m"].get<double>(), j["forward_m"].get<double>() + 0.05)
      << "straight line, 5 cm";
  EXPECT_LT(std::abs(j["final_speed_m_s"].get<double>()), 0.01) << "stopped (twin truth), 1 cm/s";
  EXPECT_FALSE(j["armed"].get<bool>());
  EXPECT_EQ(j["state"].get<std::string>(), "SYS_SAFE");
  EXPECT_FALSE(j["failsafe_seen"].get<bool>());

  // The firmware's own log agrees: it drove forward in SYS_RUN_MANUAL, and its
  // last records are disarmed, SYS_SAFE, motors at 0.
  ASSERT_EQ(fw.Stop(), 0);
  const auto rows = ReadActuationLog(dir / "storage");
  ASSERT_FALSE(rows.empty());
  const bool drove = std::any_of(rows.begin(), rows.end(), [](const ActuationRow& r) {
    return r.state == kRunManual && r.armed == 1 && r.pwm_left_us > 9000 && r.pwm_right_us > 9000;
  });
  EXPECT_TRUE(drove);
  const ActuationRow& last = rows.back();
  EXPECT_EQ(last.armed, 0);
  EXPECT_EQ(last.state, kSafe);
  EXPECT_EQ(last.pwm_left_us, 0.0);
  EXPECT_EQ(last.pwm_right_us, 0.0);
}

// A summary line (not JSON) without --json, and a refused start is one error line.
TEST(TeleopEndToEnd, NoFirmwareIsAOneLineError) {
  const fs::path dir = ScratchDir("nofw");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  auto args = TeleopArgs(gcs_port, fw_port, false);
  args.insert(args.end(), {"--connect-timeout", "0.5"});
  Child teleop(args, dir / "teleop.out", dir / "teleop.err", "/dev/null");
  EXPECT_EQ(teleop.Wait(10.0), 1);
  const std::string err = Slurp(dir / "teleop.err");
  EXPECT_THAT(err, HasSubstr("ugv teleop: error: no HEARTBEAT from the firmware within"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 2) << err;  // "waiting ..." + the error
}

// A refused start is one error line carrying the firmware's STATUSTEXT reason:
// the firmware is busy with a calibration started from its shell, so arming is
// refused and teleop exits 1 without driving.
TEST(TeleopEndToEnd, ArmingRefusalReportsTheFirmwaresReason) {
  const fs::path dir = ScratchDir("refused");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  std::string fw_err;
  int shell_port = 0;
  ASSERT_TRUE(WaitUntil(
      [&] { return (shell_port = ShellPort(fw_err = Slurp(dir / "firmware.err"))) > 0; }, 5.0))
      << fw_err;
  const int shell_fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(shell_port));
  ASSERT_EQ(::connect(shell_fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  const std::string line = "calibration\n";
  ASSERT_EQ(::write(shell_fd, line.data(), line.size()), static_cast<ssize_t>(line.size()));
  Child teleop(TeleopArgs(gcs_port, fw_port, false), dir / "teleop.out", dir / "teleop.err",
               "/dev/null");
  EXPECT_EQ(teleop.Wait(15.0), 1);
  ::close(shell_fd);
  const std::string err = Slurp(dir / "teleop.err");
  // The firmware's words (commander.cpp), passed through unchanged.
  EXPECT_THAT(err, HasSubstr("ugv teleop: error: arming refused: state does not allow arming\n"))
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 2) << err;  // "waiting ..." + the error
  EXPECT_EQ(Slurp(dir / "teleop.out"), "");
}

// Killing teleop (SIGKILL: no clean stop) while driving: the firmware's
// link-loss failsafe must stop the motors within its timeout T = 0.5 s. The
// test takes over teleop's UDP port after the kill and watches the firmware's
// SERVO_OUTPUT_RAW (10 Hz), HEARTBEAT and STATUSTEXT.
TEST(TeleopEndToEnd, SigkillWhileDrivingTriggersTheFirmwareFailsafe) {
  const fs::path dir = ScratchDir("sigkill");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  constexpr double kLinkTimeout_s = 0.5;
  FirmwareProcess fw(dir, fw_port, gcs_port, kLinkTimeout_s);
  Child teleop(TeleopArgs(gcs_port, fw_port, false), dir / "teleop.out", dir / "teleop.err");
  ASSERT_TRUE(WaitUntil(
      [&] { return Slurp(dir / "teleop.err").find("SYS_RUN_MANUAL") != std::string::npos; }, 15.0))
      << Slurp(dir / "teleop.err");
  teleop.WriteStdin("wwww");
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  teleop.Kill(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_EQ(teleop.Wait(5.0), 128 + SIGKILL);

  // Take over the port (retry while the kernel releases it).
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(gcs_port));
  ASSERT_TRUE(
      WaitUntil([&] { return ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0; }, 2.0));
  mav::LinkConfig cfg;
  cfg.sysid = 254;
  mav::Link link(cfg);
  std::optional<double> zero_after_s;
  bool failsafe_text = false, failsafe_heartbeat = false, armed_in_failsafe = true;
  std::array<std::uint8_t, 2048> buf{};
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count() < 3.0 &&
         !(zero_after_s && failsafe_text && failsafe_heartbeat)) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
    if (n <= 0) continue;
    link.Receive(
        std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), 0,
        [&](const mav::FrameView&, const mav::Message& m) {
          const double t =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
          if (const auto* s = std::get_if<mav::ServoOutputRaw>(&m)) {
            if (!zero_after_s && s->servo_raw[0] == 20000 && s->servo_raw[1] == 20000)
              zero_after_s = t;
          } else if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
            if (hb->custom_mode == kFailsafeLinkMode) {
              failsafe_heartbeat = true;
              armed_in_failsafe = (hb->base_mode & mav::kModeFlagSafetyArmed) != 0;
            }
          } else if (const auto* txt = std::get_if<mav::Statustext>(&m)) {
            if (txt->view().find("FAILSAFE: link lost") != std::string_view::npos)
              failsafe_text = true;
          }
        });
  }
  ::close(fd);
  ASSERT_TRUE(zero_after_s.has_value());
  std::printf("[ measured ] SERVO_OUTPUT_RAW at 0 %.3f s after SIGKILL (link timeout %.1f s)\n",
              *zero_after_s, kLinkTimeout_s);
  // T plus the SERVO_OUTPUT_RAW period (0.1 s) plus 0.2 s for a busy machine.
  EXPECT_LT(*zero_after_s, kLinkTimeout_s + 0.3);
  EXPECT_TRUE(failsafe_text);
  EXPECT_TRUE(failsafe_heartbeat);
  EXPECT_FALSE(armed_in_failsafe);

  // The firmware's log: driving in RUN_MANUAL, then FAILSAFE_LINK, disarmed, PWM 0.
  ASSERT_EQ(fw.Stop(), 0);
  const auto rows = ReadActuationLog(dir / "storage");
  const auto driving = std::find_if(rows.begin(), rows.end(), [](const ActuationRow& r) {
    return r.state == kRunManual && r.pwm_left_us > 9000;
  });
  ASSERT_NE(driving, rows.end());
  const auto failsafe = std::find_if(
      driving, rows.end(), [](const ActuationRow& r) { return r.state == kFailsafeLink; });
  ASSERT_NE(failsafe, rows.end());
  EXPECT_EQ(failsafe->armed, 0);
  EXPECT_EQ(failsafe->pwm_left_us, 0.0);
  EXPECT_EQ(failsafe->pwm_right_us, 0.0);
  // The last driving record before the failsafe: at most T + one 10 ms period + margin earlier.
  const auto last_drive = std::find_if(std::make_reverse_iterator(failsafe), rows.rend(),
                                       [](const ActuationRow& r) { return r.pwm_left_us != 0.0; });
  ASSERT_NE(last_drive, rows.rend());
  EXPECT_LT(failsafe->time_s - last_drive->time_s, 0.1)
      << "the motors ran until the failsafe stopped them";
}

// ---- A real terminal: tmux. ----

int Sh(const std::string& cmd) {
  const int raw = std::system(cmd.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

class Tmux {
 public:
  explicit Tmux(const fs::path& dir)
      : socket_("ugv_teleop_" + std::to_string(::getpid())), dir_(dir) {}
  ~Tmux() { Sh(Prefix() + "kill-server >/dev/null 2>&1"); }
  std::string Prefix() const { return "tmux -L " + socket_ + " "; }
  int Start(const std::string& command) {
    std::ofstream(dir_ / "run.sh") << command << "\n";
    return Sh(Prefix() + "new-session -d -s teleop -x 180 -y 20 'sh " + (dir_ / "run.sh").string() +
              "'");
  }
  void Keys(const std::string& keys) { Sh(Prefix() + "send-keys -t teleop " + keys); }
  std::string Capture() {
    const fs::path out = dir_ / "pane.txt";
    Sh(Prefix() + "capture-pane -p -t teleop > " + out.string());
    return Slurp(out);
  }

 private:
  std::string socket_;
  fs::path dir_;
};

/// The last status line on the pane ("throttle ... steer ...").
std::string StatusLine(const std::string& pane) {
  std::string last;
  std::istringstream in(pane);
  for (std::string line; std::getline(in, line);) {
    if (line.find("throttle") != std::string::npos) last = line;
  }
  return last;
}

TEST(TeleopTerminal, ArrowKeysInTmuxDriveAndQRestoresTheTerminal) {
  if (Sh("tmux -V >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "tmux is not installed (scripts/install-deps.sh)";
  const fs::path dir = ScratchDir("tmux");
  WriteTwinCalibration(dir / "storage");
  const int fw_port = FreeUdpPort(), gcs_port = FreeUdpPort();
  FirmwareProcess fw(dir, fw_port, gcs_port);
  Tmux tmux(dir);
  std::string cmd;
  for (const auto& a : TeleopArgs(gcs_port, fw_port, false)) cmd += a + " ";
  // After teleop: its exit status and the terminal settings it left behind.
  ASSERT_EQ(
      tmux.Start(cmd + "2>" + (dir / "teleop.err").string() + "; echo $? > " +
                 (dir / "exit").string() + "; stty -a > " + (dir / "stty").string() + "; sleep 30"),
      0);
  ASSERT_TRUE(WaitUntil(
      [&] { return Slurp(dir / "teleop.err").find("SYS_RUN_MANUAL") != std::string::npos; }, 15.0))
      << Slurp(dir / "teleop.err");
  ASSERT_TRUE(WaitUntil(
      [&] {
        return StatusLine(tmux.Capture()).find("| armed SYS_RUN_MANUAL |") != std::string::npos;
      },
      3.0))
      << tmux.Capture();
  tmux.Keys("Up Up Up Up Right");
  ASSERT_TRUE(WaitUntil(
      [&] {
        return StatusLine(tmux.Capture()).find("throttle  +800 steer  +200") != std::string::npos;
      },
      3.0))
      << tmux.Capture();
  // The status line shows the firmware armed in manual mode and the tracks turning.
  std::string line;
  double left_m_s = 0, right_m_s = 0;
  // Stick (800, 200) turns right: the left track faster (both forward).
  const bool moving = WaitUntil(
      [&] {
        line = StatusLine(tmux.Capture());
        return WheelSpeeds(line, &left_m_s, &right_m_s) && left_m_s > 0.05 && right_m_s > 0.02;
      },
      4.0);
  EXPECT_TRUE(moving) << line;
  EXPECT_THAT(line, HasSubstr("armed SYS_RUN_MANUAL"));
  tmux.Keys("Space");
  EXPECT_TRUE(WaitUntil(
      [&] {
        line = StatusLine(tmux.Capture());
        return line.find("throttle    +0 steer    +0") != std::string::npos &&
               WheelSpeeds(line, &left_m_s, &right_m_s) && std::abs(left_m_s) < 0.01 &&
               std::abs(right_m_s) < 0.01;
      },
      4.0))
      << line;
  tmux.Keys("q");
  ASSERT_TRUE(
      WaitUntil([&] { return fs::exists(dir / "stty") && !Slurp(dir / "stty").empty(); }, 10.0))
      << tmux.Capture();
  EXPECT_EQ(Slurp(dir / "exit"), "0\n") << Slurp(dir / "teleop.err");
  const std::string pane = tmux.Capture();
  EXPECT_THAT(pane, HasSubstr("disarmed, SYS_SAFE"));
  // Canonical mode and echo are back (stty prints "icanon"/"echo", "-icanon" when off).
  const std::string stty = Slurp(dir / "stty");
  EXPECT_THAT(stty, HasSubstr(" icanon"));
  EXPECT_THAT(stty, ::testing::Not(HasSubstr("-icanon")));
  EXPECT_THAT(stty, ::testing::Not(HasSubstr("-echo ")));
}

}  // namespace
