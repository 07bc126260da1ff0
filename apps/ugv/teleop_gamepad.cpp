#include "teleop_gamepad.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "interrupt.h"
#include "teleop_summary.h"
#include "ugv/teleop/gamepad_driver.h"

namespace ugv::cli {
namespace {

namespace tp = ::ugv::teleop;
using Clock = std::chrono::steady_clock;

void Note(const std::string& line) { fmt::print(stderr, "\r\033[Kugv teleop: {}\n", line); }
void PlainNote(const std::string& line) { fmt::print(stderr, "ugv teleop: {}\n", line); }

std::string StatusLine(const tp::GamepadDriver& d, const tp::TeleopSession& session) {
  const client::Telemetry t = session.telemetry();
  const double l = t.wheels ? t.wheels->left_m_s : 0.0, r = t.wheels ? t.wheels->right_m_s : 0.0;
  return fmt::format("pad {:8} throttle {:+5d} steer {:+5d}{} | {} {} | wheels L {:+.3f} R {:+.3f}",
                     tp::ToString(d.state()), d.stick().throttle, d.stick().steer,
                     d.centring() ? " (centre)" : "", t.armed ? "armed" : "disarmed", t.ModeName(),
                     l, r);
}

// Why the run ended, for the summary.
std::string EndedBy(const tp::GamepadDriver& d, const tp::PadLink& pad) {
  if (InterruptScope::requested()) return "interrupted";
  if (d.state() == tp::DriveState::kQuit) return "stop button";
  if (pad.finished()) return "recording ended";
  return "?";
}

}  // namespace

int RunGamepadTeleop(const GamepadRun& run, tp::TeleopSession& session) {
  const bool status_line = ::isatty(STDOUT_FILENO) != 0 && !run.json;
  const auto note = status_line ? Note : PlainNote;
  tp::PadLink pad(run.pad, note);  // a bad mapping or recording fails before the firmware is asked
  note(fmt::format("waiting for the firmware's HEARTBEAT ({:.0f} s)", run.connect_timeout_s));
  session.Connect(run.connect_timeout_s, run.no_link);
  tp::TeleopTarget target(session, run.connect_timeout_s, run.no_link, note);
  tp::GamepadDriver driver(target, note);
  const auto start = Clock::now();
  auto next_status = start;
  while (!InterruptScope::requested() && driver.state() != tp::DriveState::kQuit) {
    driver.Update(pad.Poll(0.02));
    if (pad.finished() && !pad.present()) break;  // a recording ended (after its removal)
    if (status_line && Clock::now() >= next_status) {
      fmt::print("\r\033[K{}", StatusLine(driver, session));
      std::fflush(stdout);
      next_status = Clock::now() + std::chrono::milliseconds(100);
    }
  }
  const std::string ended = EndedBy(driver, pad);
  const bool clean = driver.Finish();
  if (status_line) fmt::print("\r\033[K{}\n", StatusLine(driver, session));
  const double duration_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (run.json) {
    nlohmann::json j = DriveSummaryJson(session, clean, duration_s);
    j["gamepad"] = pad.device_name();
    j["presses"] = driver.presses();
    j["engagements"] = driver.engagements();
    j["removals"] = pad.removals();
    j["stopped_by_removal"] = driver.removals_while_engaged();
    j["ended_by"] = ended;
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("teleop (gamepad): {} presses, {} arming(s), {} removal(s) in {:.1f} s, {}; {}\n",
               driver.presses(), driver.engagements(), pad.removals(), duration_s,
               DriveSummaryText(session), ended);
  }
  if (!clean)
    throw std::runtime_error(
        "the firmware did not confirm SYS_SAFE and disarmed: check it (shell `disarm`)");
  return 0;
}

}  // namespace ugv::cli
