// ugv teleop: drive the robot from the keyboard through the firmware's
// SYS_RUN_MANUAL (docs/firmware.md, "Manual driving with ugv teleop").
//
// The terminal side: keys in, a status line and the summary out. The session
// with the firmware (start sequence, MANUAL_CONTROL held at 10 Hz, stop
// sequence, the drive measured by the twin's truth) is ugv/teleop/teleop_session.h, over
// the one firmware client (client/firmware_client.h).

#include <fmt/format.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "command.h"
#include "interrupt.h"
#include "teleop_gamepad.h"
#include "teleop_keys.h"
#include "teleop_summary.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"
#include "ugv/teleop/teleop_session.h"

namespace ugv::cli {
namespace {

namespace mav = ugv::mavlink;
using teleop::Key;
using teleop::Stick;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string udp_local = "127.0.0.1:14550";
  std::string udp_remote = "127.0.0.1:14556";
  std::string key_file;
  int step = 200;
  double connect_timeout_s = 10.0;
  bool json = false;
  bool gamepad = false;  ///< --gamepad [DEVICE] or --gamepad-events FILE
  ugv::teleop::PadOptions pad;
};

std::string NoLinkMessage(const Options& o) {
  return fmt::format(
      "no HEARTBEAT from the firmware within {:.1f} s: is ugv-firmware running and sending to {} "
      "(--udp-local), listening on {} (--udp-remote)?",
      o.connect_timeout_s, o.udp_local, o.udp_remote);
}

/// The terminal side of a teleop run: keys -> stick, the status line, the summary.
class TerminalUi {
 public:
  TerminalUi(const Options& o, ugv::teleop::TeleopSession& session) : o_(o), session_(session) {}
  int Run();

 private:
  void Drive();
  std::string StatusLine(Stick s) const;
  void PrintSummary(bool clean) const;

  const Options& o_;
  ugv::teleop::TeleopSession& session_;
  bool terminal_ = false;     ///< keys from a terminal (else scripted input)
  bool status_line_ = false;  ///< redraw a status line on stdout
  std::uint64_t keys_ = 0;
  Clock::time_point drive_start_{}, drive_end_{};
};

std::string TerminalUi::StatusLine(Stick s) const {
  const client::Telemetry t = session_.telemetry();
  const bool stale =
      !t.heartbeat || std::chrono::duration<double>(Clock::now() - t.last_heartbeat).count() > 3.0;
  const double l = t.wheels ? t.wheels->left_m_s : 0.0, r = t.wheels ? t.wheels->right_m_s : 0.0;
  return fmt::format("throttle {:+5d} steer {:+5d} | {} {} | wheels L {:+.3f} R {:+.3f} m/s | {}",
                     s.throttle, s.steer, stale ? "NO LINK" : (t.armed ? "armed" : "disarmed"),
                     t.ModeName(), l, r, t.statustext);
}

int TerminalColumns() {
  winsize w{};
  if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 0) return w.ws_col;
  return 80;
}

void TerminalUi::Drive() {
  teleop::KeyDecoder decoder;
  std::deque<Key> pending;
  Stick stick;
  bool eof = false;
  auto resume_at = Clock::now();  // scripted '.' pauses
  auto next_status = Clock::now();
  drive_start_ = Clock::now();
  session_.BeginMeasuring();
  fmt::print(stderr,
             "ugv teleop: armed, SYS_RUN_MANUAL: arrows/WASD step the stick by {}, space stops, q "
             "quits{}\n",
             o_.step, terminal_ ? "" : " (scripted input from stdin)");
  std::array<char, 256> buf{};
  while (!InterruptScope::requested()) {
    // Act on the keys read so far (a scripted '.' holds the rest for 0.1 s).
    bool quit = false;
    while (!pending.empty() && Clock::now() >= resume_at) {
      const Key k = pending.front();
      pending.pop_front();
      if (k != Key::kPause) ++keys_;
      if (k == Key::kQuit) {
        quit = true;
        break;
      }
      if (k == Key::kPause) {
        if (!terminal_) resume_at = Clock::now() + std::chrono::milliseconds(100);
        continue;
      }
      const Stick next = teleop::ApplyKey(stick, k, o_.step);
      if (next.throttle != stick.throttle || next.steer != stick.steer) session_.SetStick(next);
      stick = next;
    }
    if (quit || (eof && pending.empty())) break;
    if (status_line_ && Clock::now() >= next_status) {
      std::string line = StatusLine(stick);
      const auto cols = static_cast<std::size_t>(std::max(20, TerminalColumns() - 1));
      if (line.size() > cols) line.resize(cols);  // a wrapped line could not be redrawn with \r
      fmt::print("\r\033[K{}", line);
      std::fflush(stdout);
      next_status = Clock::now() + std::chrono::milliseconds(100);
    }
    int timeout_ms = 50;
    if (!pending.empty()) {
      timeout_ms = static_cast<int>(std::clamp<long>(
          std::chrono::duration_cast<std::chrono::milliseconds>(resume_at - Clock::now()).count(),
          0, 50));
    }
    if (eof) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      continue;
    }
    pollfd p{STDIN_FILENO, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready <= 0) {
      if (ready == 0) decoder.Flush();  // a lone ESC stays a lone ESC
      continue;
    }
    const ssize_t n = ::read(STDIN_FILENO, buf.data(), buf.size());
    // A terminal in VMIN = 0 mode reads 0 bytes when nothing is there; only a
    // hang-up ends it. For a pipe or file, 0 is the end of the script.
    if (n == 0 && terminal_ && (p.revents & (POLLHUP | POLLERR)) == 0) continue;
    if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) {
      eof = true;
      continue;
    }
    if (n < 0) continue;
    for (const Key k : decoder.Feed(std::string_view(buf.data(), static_cast<std::size_t>(n)))) {
      pending.push_back(k);
    }
  }
  if (status_line_) fmt::print("\r\033[K{}\n", StatusLine(stick));
}

void TerminalUi::PrintSummary(bool clean) const {
  const double duration_s = drive_end_ > drive_start_
                                ? std::chrono::duration<double>(drive_end_ - drive_start_).count()
                                : 0.0;
  if (o_.json) {
    nlohmann::json j = DriveSummaryJson(session_, clean, duration_s);
    j["keys"] = keys_;
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("teleop: {} keys in {:.1f} s, {}\n", keys_, duration_s, DriveSummaryText(session_));
}

int TerminalUi::Run() {
  terminal_ = ::isatty(STDIN_FILENO) != 0;
  status_line_ = terminal_ && ::isatty(STDOUT_FILENO) != 0;
  fmt::print(stderr, "ugv teleop: waiting for the firmware's HEARTBEAT on udp {} (sending to {})\n",
             o_.udp_local, o_.udp_remote);
  session_.Start(o_.connect_timeout_s, NoLinkMessage(o_),
                 [](const std::string& step) { fmt::print(stderr, "ugv teleop: {}\n", step); });
  {
    teleop::RawTerminal raw(STDIN_FILENO);
    Drive();
  }  // terminal restored before anything else is printed
  drive_end_ = Clock::now();
  const bool clean = session_.Stop();
  PrintSummary(clean);
  if (!clean) {
    throw std::runtime_error(
        "the firmware did not confirm SYS_SAFE and disarmed: check it (shell `disarm`)");
  }
  return 0;
}

const bool kRegistered = RegisterCommand({
    "teleop",
    "Drive the robot from the keyboard or a gamepad (MANUAL_CONTROL to the firmware's "
    "SYS_RUN_MANUAL)",
    75,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.footer(
          "Keys: arrow up/w and down/s step the throttle, arrow left/a and right/d step the "
          "steering,\n"
          "space zeroes both (stop), q (or Ctrl-C, Ctrl-D) quits. A terminal sends no key-up "
          "events,\n"
          "so the stick is not held: each press moves it one --step and it stays there.\n"
          "On start: waits for the firmware's HEARTBEAT, runs the magnetometer calibration when "
          "the\n"
          "firmware reports it uncalibrated (the robot turns in place, about 2 s on the twin), "
          "arms and selects\n"
          "SYS_RUN_MANUAL. On q, end of input or Ctrl-C: zero stick, SYS_SAFE, disarm.\n"
          "When stdin is not a terminal, its bytes are the keys (scripted input): the same keys "
          "and\n"
          "escape sequences, '.' waits 0.1 s, other bytes are ignored, end of input quits; a "
          "summary\n"
          "line (or with --json a JSON object) is printed at the end, e.g.\n"
          "  printf 'www..........  q' | ugv teleop --json\n"
          "With --gamepad: the robot waits disarmed; the pad's arm button arms (SYS_RUN_MANUAL; "
          "centre the\n"
          "sticks to drive), disarm disarms, mode switches SYS_RUN_AUTO/MANUAL, stop stops and "
          "quits; the pad\n"
          "removed stops and disarms at once (arm again once it is back). docs/firmware.md, "
          "\"Driving with a gamepad\".");
      app.add_option("--udp-local", o->udp_local,
                     "HOST:PORT where the firmware's telemetry is received")
          ->capture_default_str();
      app.add_option("--udp-remote", o->udp_remote, "HOST:PORT of the firmware (its --udp-local)")
          ->capture_default_str();
      app.add_option("--signing-key", o->key_file,
                     "File with the 32-byte signing secret as 64 hex characters");
      app.add_option("--step", o->step, "Stick step per key press (stick units, full stick = 1000)")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000));
      app.add_option("--connect-timeout", o->connect_timeout_s,
                     "Seconds to wait for the firmware's HEARTBEAT")
          ->capture_default_str()
          ->check(CLI::Range(0.1, 3600.0));
      app.add_flag("--json", o->json, "Print the final summary as a JSON object");
      CLI::Option* gamepad =
          app.add_option("--gamepad", o->pad.device,
                         "Drive with a gamepad: DEVICE (/dev/input/eventN) or, without one, the "
                         "first device with gamepad capabilities (waited for, found again after "
                         "removal)")
              ->expected(0, 1);
      app.add_option("--gamepad-map", o->pad.map_file,
                     "Gamepad mapping YAML (default: the bundled one for the device, "
                     "config/gamepads/)");
      app.add_option("--gamepad-events", o->pad.events_file,
                     "Replay an evemu-record file as the gamepad (its end is the pad's removal)");
      return [o, gamepad]() {
        o->gamepad = gamepad->count() > 0 || !o->pad.events_file.empty();
        const io::SocketAddress local = io::ParseSocketAddress(o->udp_local, "--udp-local");
        const io::SocketAddress remote = io::ParseSocketAddress(o->udp_remote, "--udp-remote");
        mav::LinkConfig cfg;
        cfg.sysid = 255;   // a ground station
        cfg.compid = 190;  // MAV_COMP_ID_MISSIONPLANNER
        if (!o->key_file.empty()) cfg.key = io::ReadSigningKeyFile(o->key_file, "--signing-key");
        io::UdpSocket socket(local, remote, "--udp-local");
        InterruptScope interrupt;  // Ctrl-C ends the session: zero stick, SYS_SAFE, disarm, exit 0
        ugv::teleop::TeleopSession session(socket, cfg, InterruptScope::flag());
        if (o->gamepad) {
          GamepadRun run;
          run.pad = o->pad;
          run.connect_timeout_s = o->connect_timeout_s;
          run.no_link = NoLinkMessage(*o);
          run.json = o->json;
          return RunGamepadTeleop(run, session);
        }
        TerminalUi ui(*o, session);
        return ui.Run();
      };
    },
});

}  // namespace
}  // namespace ugv::cli
