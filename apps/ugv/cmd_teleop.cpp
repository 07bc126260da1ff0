// ugv teleop: drive the robot from the keyboard through the firmware's
// SYS_RUN_MANUAL (docs/firmware.md, "Manual driving with ugv teleop").
//
// Threads: the main thread reads keys and runs the start/stop sequence, a
// sender sends HEARTBEAT (1 Hz) and, while driving, MANUAL_CONTROL (10 Hz), a
// receiver decodes the firmware's telemetry into Telemetry. The Link is shared
// by one receiving thread and the senders (which serialise on a mutex), as
// link.h allows.

#include <fmt/format.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "command.h"
#include "teleop_keys.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/host/twin_hal.h"
#include "ugv/mavlink/link.h"

namespace ugv::cli {
namespace {

namespace mav = ugv::mavlink;
namespace host = ugv::firmware::host;
using firmware::FsmState;
using teleop::Key;
using teleop::Stick;
using Clock = std::chrono::steady_clock;

constexpr double kControlPeriod_s = 0.1;    // MANUAL_CONTROL at 10 Hz
constexpr double kHeartbeatPeriod_s = 1.0;  // HEARTBEAT at 1 Hz
constexpr double kAckTimeout_s = 1.0;       // per attempt; loopback answers in ms
constexpr int kAckAttempts = 3;
constexpr double kCalibrationTimeout_s = 60.0;  // the firmware's own limit is shorter
constexpr double kWheelSpeedWindow_s =
    0.2;  // encoder differences over >= 0.2 s (1 count = 0.44 mm)

std::atomic<bool> g_interrupted{false};
extern "C" void OnTeleopSignal(int) { g_interrupted.store(true); }

struct Options {
  std::string udp_local = "127.0.0.1:14550";
  std::string udp_remote = "127.0.0.1:14556";
  std::string key_file;
  int step = 200;
  double connect_timeout_s = 10.0;
  bool json = false;
};

std::string StateName(std::uint32_t custom_mode) {
  if (custom_mode > static_cast<std::uint32_t>(FsmState::kFailsafeStorage))
    return fmt::format("mode {}", custom_mode);
  return std::string(firmware::ToString(static_cast<FsmState>(custom_mode)));
}

struct Pose {
  double x_m = 0, y_m = 0, psi_rad = 0;
};

/// What the firmware last told us (guarded by Session::mutex_).
struct Telemetry {
  bool heartbeat = false;
  std::uint32_t state = 0;  ///< HEARTBEAT custom_mode = FsmState
  bool armed = false;
  std::uint64_t heartbeats = 0;
  Clock::time_point last_heartbeat{};
  std::optional<bool> mag_calibrated;  ///< from UGV_MAG_HEADING
  // Wheel speeds from WHEEL_DISTANCE: differences over kWheelSpeedWindow_s.
  std::deque<std::array<double, 3>> wheel_window;  ///< (t_s, left_m, right_m)
  double wheel_left_m_s = 0, wheel_right_m_s = 0;
  // STATUSTEXT: the newest one and a running count (to find the reason of a refusal).
  std::string statustext;
  std::uint64_t statustexts = 0;
  bool failsafe_seen = false;
  std::string failsafe_text;
  // COMMAND_ACK per command: result and a running count.
  std::map<std::uint16_t, std::pair<std::uint8_t, std::uint64_t>> acks;
  // Twin truth (UGV_TRUTH): the latest pose and the path length while driving.
  std::optional<Pose> truth;
  double truth_v_m_s = 0;
  bool measuring = false;
  std::optional<Pose> start_pose;
  Pose last_pose;
  double path_m = 0, max_speed_m_s = 0;
};

class Session {
 public:
  Session(const Options& o, host::UdpSocket& socket, const mav::LinkConfig& cfg)
      : options_(o), socket_(socket), link_(cfg) {}
  ~Session() { StopThreads(); }

  int Run();

 private:
  void StartThreads();
  void StopThreads();
  void ReceiveLoop(const std::stop_token& st);
  void SendLoop(const std::stop_token& st);
  void OnMessage(const mav::Message& m);
  void OnText(std::string text);  ///< a whole STATUSTEXT (chunks reassembled)
  void Send(const mav::Message& m);
  void SendStick(Stick s);

  /// Waits until pred(telemetry) holds (true), or timeout / Ctrl-C (false).
  template <class Pred>
  bool WaitFor(Pred pred, double timeout_s, bool interruptible = true);
  /// Sends COMMAND_LONG and waits for its ACK; returns the result, or nullopt
  /// without an answer. On DENIED `reason` gets the firmware's STATUSTEXT.
  std::optional<std::uint8_t> Command(std::uint16_t command, float p1, float p2,
                                      std::string* reason);
  std::string NoAck(const std::string& what) const;  ///< the error text, with a signing hint
  void Connect();
  void CalibrateIfNeeded();
  void Arm();
  void Drive();
  bool Shutdown();  ///< zero stick, safe, disarm; false when the firmware did not confirm
  std::string StatusLine(Stick s) const;
  void PrintSummary(bool clean) const;

  const Options& options_;
  host::UdpSocket& socket_;
  mav::Link link_;
  mav::StatustextAssembler texts_;  ///< used by the receiving thread only
  std::mutex send_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  Telemetry t_;
  std::atomic<bool> signed_telemetry_{false};  ///< the firmware signs: it may require signing
  std::atomic<bool> sending_stick_{false};     ///< MANUAL_CONTROL at 10 Hz
  std::atomic<int> stick_throttle_{0}, stick_steer_{0};
  std::jthread rx_, tx_;
  bool terminal_ = false;     ///< keys from a terminal (else scripted input)
  bool status_line_ = false;  ///< redraw a status line on stdout
  bool armed_by_us_ = false;
  bool calibrated_now_ = false;
  std::uint64_t keys_ = 0;
  Clock::time_point drive_start_{}, drive_end_{};
};

std::uint64_t NowSigning() {
  return mav::SigningTimestampFromUnixUs(
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count()));
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void Session::StartThreads() {
  rx_ = std::jthread([this](std::stop_token st) { ReceiveLoop(st); });
  tx_ = std::jthread([this](std::stop_token st) { SendLoop(st); });
}

void Session::StopThreads() {
  for (std::jthread* th : {&tx_, &rx_}) {
    th->request_stop();
    if (th->joinable()) th->join();
  }
}

void Session::Send(const mav::Message& m) {
  std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
  std::lock_guard lock(send_mutex_);
  const std::size_t n = link_.Pack(m, NowSigning(), buf);
  socket_.Send(std::span<const std::uint8_t>(buf.data(), n));
}

void Session::SendStick(Stick s) {
  mav::ManualControl mc;
  mc.x = static_cast<std::int16_t>(s.throttle);
  mc.r = static_cast<std::int16_t>(s.steer);
  mc.target = 1;
  Send(mc);
}

void Session::SendLoop(const std::stop_token& st) {
  auto next_hb = Clock::now();
  auto next_control = Clock::now();
  while (!st.stop_requested()) {
    const auto now = Clock::now();
    if (now >= next_hb) {
      mav::Heartbeat hb;
      hb.type = mav::kMavTypeGcs;
      hb.autopilot = mav::kMavAutopilotInvalid;
      hb.system_status = mav::kMavStateActive;
      Send(hb);
      next_hb += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(kHeartbeatPeriod_s));
    }
    if (now >= next_control) {
      if (sending_stick_.load()) SendStick({stick_throttle_.load(), stick_steer_.load()});
      next_control += std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(kControlPeriod_s));
    }
    std::this_thread::sleep_until(std::min(next_hb, next_control));
  }
}

void Session::ReceiveLoop(const std::stop_token& st) {
  std::array<std::uint8_t, 2048> buf{};
  while (!st.stop_requested()) {
    const long n = socket_.Receive(buf, 50);
    if (n <= 0) continue;
    link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)),
                  NowSigning(), [this](const mav::FrameView& f, const mav::Message& m) {
                    if (f.sysid != 1) return;  // the firmware only
                    if (f.is_signed()) signed_telemetry_.store(true);
                    if (const auto* txt = std::get_if<mav::Statustext>(&m)) {
                      // Chunked texts are reassembled: the handler sees each text whole.
                      for (auto& t : texts_.Add(f.sysid, f.compid, *txt)) OnText(std::move(t.text));
                      return;
                    }
                    OnMessage(m);
                  });
  }
}

void Session::OnMessage(const mav::Message& m) {
  {
    std::lock_guard lock(mutex_);
    Telemetry& t = t_;
    if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
      t.heartbeat = true;
      t.state = hb->custom_mode;
      t.armed = (hb->base_mode & mav::kModeFlagSafetyArmed) != 0;
      ++t.heartbeats;
      t.last_heartbeat = Clock::now();
      if (firmware::IsFailure(
              static_cast<FsmState>(std::min<std::uint32_t>(hb->custom_mode, 255)))) {
        if (!t.failsafe_seen && t.failsafe_text.empty())
          t.failsafe_text = StateName(hb->custom_mode);
        t.failsafe_seen = true;
      }
    } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
      t.mag_calibrated = mh->calibrated != 0;
    } else if (const auto* wd = std::get_if<mav::WheelDistance>(&m)) {
      if (wd->count >= 2) {
        const double ts = static_cast<double>(wd->time_usec) * 1e-6;
        t.wheel_window.push_back({ts, wd->distance_m[0], wd->distance_m[1]});
        while (t.wheel_window.size() > 2 && ts - t.wheel_window[1][0] >= kWheelSpeedWindow_s) {
          t.wheel_window.pop_front();
        }
        const auto& a = t.wheel_window.front();
        const double dt = ts - a[0];
        if (dt > 1e-3) {
          t.wheel_left_m_s = (wd->distance_m[0] - a[1]) / dt;
          t.wheel_right_m_s = (wd->distance_m[1] - a[2]) / dt;
        }
      }
    } else if (const auto* tr = std::get_if<mav::UgvTruth>(&m)) {
      const Pose p{tr->x_m, tr->y_m, tr->psi_rad};
      if (t.measuring) {
        if (!t.start_pose) {
          t.start_pose = p;
        } else {
          t.path_m += std::hypot(p.x_m - t.last_pose.x_m, p.y_m - t.last_pose.y_m);
        }
        t.last_pose = p;
        t.max_speed_m_s = std::max(t.max_speed_m_s, std::abs(static_cast<double>(tr->v_m_s)));
      }
      t.truth = p;
      t.truth_v_m_s = tr->v_m_s;
    } else if (const auto* ack = std::get_if<mav::CommandAck>(&m)) {
      auto& slot = t.acks[ack->command];
      slot = {ack->result, slot.second + 1};
    }
  }
  changed_.notify_all();
}

void Session::OnText(std::string text) {
  {
    std::lock_guard lock(mutex_);
    Telemetry& t = t_;
    t.statustext = std::move(text);
    ++t.statustexts;
    if (t.statustext.rfind("FAILSAFE", 0) == 0) {
      t.failsafe_seen = true;
      t.failsafe_text = t.statustext;
    }
  }
  changed_.notify_all();
}

template <class Pred>
bool Session::WaitFor(Pred pred, double timeout_s, bool interruptible) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
  std::unique_lock lock(mutex_);
  while (!pred(t_)) {
    if (interruptible && g_interrupted.load()) return false;
    if (Clock::now() >= end) return false;
    // Wake up now and then to see a Ctrl-C even when no telemetry arrives.
    changed_.wait_until(lock, std::min(end, Clock::now() + std::chrono::milliseconds(50)));
  }
  return true;
}

std::optional<std::uint8_t> Session::Command(std::uint16_t command, float p1, float p2,
                                             std::string* reason) {
  mav::CommandLong c;
  c.command = command;
  c.param[0] = p1;
  c.param[1] = p2;
  c.target_system = 1;
  c.target_component = 1;
  for (int attempt = 0; attempt < kAckAttempts; ++attempt) {
    std::uint64_t acks_before = 0, texts_before = 0;
    {
      std::lock_guard lock(mutex_);
      acks_before = t_.acks[command].second;
      texts_before = t_.statustexts;
    }
    c.confirmation = static_cast<std::uint8_t>(attempt);
    Send(c);
    if (!WaitFor([&](const Telemetry& t) { return t.acks.at(command).second > acks_before; },
                 kAckTimeout_s, false)) {
      continue;
    }
    std::uint8_t result = 0;
    {
      std::lock_guard lock(mutex_);
      result = t_.acks.at(command).first;
    }
    if (result != mav::kResultAccepted && reason) {
      // The firmware queues the STATUSTEXT with the reason right after the ACK.
      WaitFor([&](const Telemetry& t) { return t.statustexts > texts_before; }, 0.5, false);
      std::lock_guard lock(mutex_);
      *reason = t_.statustexts > texts_before ? t_.statustext
                                              : fmt::format("COMMAND_ACK result {}", result);
    }
    return result;
  }
  return std::nullopt;
}

std::string Session::NoAck(const std::string& what) const {
  std::string hint;
  if (!link_.config().key && signed_telemetry_.load()) {
    hint = ": the firmware signs its frames and may require signed commands (--signing-key FILE)";
  }
  return fmt::format("no COMMAND_ACK for {}{}", what, hint);
}

void Session::Connect() {
  fmt::print(stderr, "ugv teleop: waiting for the firmware's HEARTBEAT on udp {} (sending to {})\n",
             options_.udp_local, options_.udp_remote);
  if (!WaitFor([](const Telemetry& t) { return t.heartbeat; }, options_.connect_timeout_s)) {
    if (g_interrupted.load())
      throw std::runtime_error("interrupted while waiting for the firmware");
    throw std::runtime_error(fmt::format(
        "no HEARTBEAT from the firmware within {:.1f} s: is ugv-firmware running and sending to {} "
        "(--udp-local), listening on {} (--udp-remote)?",
        options_.connect_timeout_s, options_.udp_local, options_.udp_remote));
  }
}

void Session::CalibrateIfNeeded() {
  // UGV_MAG_HEADING comes at 50 Hz; without it (an older firmware) arming tells.
  WaitFor([](const Telemetry& t) { return t.mag_calibrated.has_value(); }, 2.0);
  {
    std::lock_guard lock(mutex_);
    if (!t_.mag_calibrated || *t_.mag_calibrated) return;
  }
  fmt::print(stderr,
             "ugv teleop: magnetometer uncalibrated: calibrating (the robot turns in place)\n");
  std::uint64_t texts_before = 0;
  {
    std::lock_guard lock(mutex_);
    texts_before = t_.statustexts;
  }
  std::string reason;
  const auto r = Command(mav::kCmdPreflightCalibration, 0.0f, 1.0f, &reason);
  if (!r) throw std::runtime_error(NoAck("the magnetometer calibration (COMMAND_LONG 241)"));
  if (*r != mav::kResultAccepted) throw std::runtime_error(reason);
  std::string outcome;
  const bool finished = WaitFor(
      [&](const Telemetry& t) {
        if (t.statustexts > texts_before && (t.statustext.rfind("calibration done", 0) == 0 ||
                                             t.statustext.rfind("calibration failed", 0) == 0)) {
          outcome = t.statustext;
          return true;
        }
        return false;
      },
      kCalibrationTimeout_s);
  if (!finished) {
    if (g_interrupted.load())
      throw std::runtime_error("interrupted during the magnetometer calibration");
    throw std::runtime_error(fmt::format(
        "the magnetometer calibration did not finish within {:.0f} s", kCalibrationTimeout_s));
  }
  if (outcome.rfind("calibration failed", 0) == 0) throw std::runtime_error(outcome);
  // Arming needs the firmware back in SYS_SAFE.
  WaitFor([](const Telemetry& t) { return t.state == static_cast<std::uint32_t>(FsmState::kSafe); },
          3.0);
  calibrated_now_ = true;
  fmt::print(stderr, "ugv teleop: {}\n", outcome);
}

void Session::Arm() {
  std::string reason;
  const auto r = Command(mav::kCmdComponentArmDisarm, 1.0f, 0.0f, &reason);
  if (!r) throw std::runtime_error(NoAck("arming (COMMAND_LONG 400)"));
  if (*r != mav::kResultAccepted) throw std::runtime_error(reason);
  armed_by_us_ = true;
  // MANUAL_CONTROL (zero stick) from now on: once in SYS_RUN_MANUAL the firmware
  // needs a valid message every link timeout (0.5 s), and HEARTBEAT is only 1 Hz.
  stick_throttle_.store(0);
  stick_steer_.store(0);
  sending_stick_.store(true);
  const auto m = Command(mav::kCmdDoSetMode, static_cast<float>(mav::kModeFlagCustomModeEnabled),
                         static_cast<float>(FsmState::kRunManual), &reason);
  if (!m) throw std::runtime_error(NoAck("selecting SYS_RUN_MANUAL (COMMAND_LONG 176)"));
  if (*m != mav::kResultAccepted) throw std::runtime_error(reason);
  // The ACK says the firmware switched; its next HEARTBEAT (1 Hz) shows it, so
  // the status line is right from the first key on.
  WaitFor(
      [](const Telemetry& t) {
        return t.armed && t.state == static_cast<std::uint32_t>(FsmState::kRunManual);
      },
      1.5);
}

std::string Session::StatusLine(Stick s) const {
  std::lock_guard lock(mutex_);
  const bool stale = !t_.heartbeat || SecondsSince(t_.last_heartbeat) > 3.0;
  return fmt::format("throttle {:+5d} steer {:+5d} | {} {} | wheels L {:+.3f} R {:+.3f} m/s | {}",
                     s.throttle, s.steer, stale ? "NO LINK" : (t_.armed ? "armed" : "disarmed"),
                     StateName(t_.state), t_.wheel_left_m_s, t_.wheel_right_m_s, t_.statustext);
}

int TerminalColumns() {
  winsize w{};
  if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col > 0) return w.ws_col;
  return 80;
}

void Session::Drive() {
  teleop::KeyDecoder decoder;
  std::deque<Key> pending;
  Stick stick;
  bool eof = false;
  auto resume_at = Clock::now();  // scripted '.' pauses
  auto next_status = Clock::now();
  drive_start_ = Clock::now();
  {
    std::lock_guard lock(mutex_);
    t_.measuring = true;
  }
  fmt::print(stderr,
             "ugv teleop: armed, SYS_RUN_MANUAL: arrows/WASD step the stick by {}, space stops, q "
             "quits{}\n",
             options_.step, terminal_ ? "" : " (scripted input from stdin)");
  std::array<char, 256> buf{};
  while (!g_interrupted.load()) {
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
      stick = teleop::ApplyKey(stick, k, options_.step);
      stick_throttle_.store(stick.throttle);
      stick_steer_.store(stick.steer);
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

bool Session::Shutdown() {
  // Zero the stick first (and tell the firmware at once), then leave the mode.
  stick_throttle_.store(0);
  stick_steer_.store(0);
  if (sending_stick_.load()) SendStick({});
  drive_end_ = Clock::now();
  bool ok = true;
  std::string reason;
  // Zero-stick MANUAL_CONTROL keeps going until SYS_SAFE, so the link stays up.
  const auto safe = Command(mav::kCmdDoSetMode, static_cast<float>(mav::kModeFlagCustomModeEnabled),
                            static_cast<float>(FsmState::kSafe), &reason);
  sending_stick_.store(false);
  bool in_failure = false;
  {
    std::lock_guard lock(mutex_);
    in_failure = firmware::IsFailure(static_cast<FsmState>(std::min<std::uint32_t>(t_.state, 255)));
  }
  // A failure state has stopped the motors and disarmed already; it leaves to
  // SYS_SAFE by itself (docs/firmware.md), so a refused select_safe is no fault.
  if (!safe || (*safe != mav::kResultAccepted && !in_failure)) {
    fmt::print(stderr, "ugv teleop: selecting SYS_SAFE failed: {}\n",
               safe ? reason : "no COMMAND_ACK");
    ok = false;
  }
  const auto disarm = Command(mav::kCmdComponentArmDisarm, 0.0f, 0.0f, &reason);
  if (!disarm || *disarm != mav::kResultAccepted) {
    fmt::print(stderr, "ugv teleop: disarming failed: {}\n", disarm ? reason : "no COMMAND_ACK");
    ok = false;
  }
  // Report what the firmware says after the disarm: its next HEARTBEAT (1 Hz).
  std::uint64_t hb_before = 0;
  {
    std::lock_guard lock(mutex_);
    hb_before = t_.heartbeats;
  }
  WaitFor([&](const Telemetry& t) { return t.heartbeats > hb_before; }, 1.5, false);
  {
    std::lock_guard lock(mutex_);
    t_.measuring = false;
    if (t_.armed) ok = false;
  }
  return ok;
}

void Session::PrintSummary(bool clean) const {
  std::lock_guard lock(mutex_);
  const double duration_s = drive_end_ > drive_start_
                                ? std::chrono::duration<double>(drive_end_ - drive_start_).count()
                                : 0.0;
  double forward_m = 0.0;
  if (t_.start_pose && t_.truth) {
    // Displacement along the heading at the start of driving.
    const Pose& a = *t_.start_pose;
    forward_m = (t_.last_pose.x_m - a.x_m) * std::cos(a.psi_rad) +
                (t_.last_pose.y_m - a.y_m) * std::sin(a.psi_rad);
  }
  if (options_.json) {
    nlohmann::json j;
    auto pose = [](const Pose& p) {
      return nlohmann::json{{"x_m", p.x_m}, {"y_m", p.y_m}, {"psi_rad", p.psi_rad}};
    };
    j["ok"] = clean;
    j["keys"] = keys_;
    j["drive_duration_s"] = duration_s;
    j["calibrated_magnetometer"] = calibrated_now_;
    j["armed"] = t_.armed;
    j["state"] = StateName(t_.state);
    j["failsafe_seen"] = t_.failsafe_seen;
    j["failsafe"] = t_.failsafe_text;
    j["statustext"] = t_.statustext;
    j["truth"] = t_.start_pose.has_value();
    if (t_.start_pose) {
      j["distance_m"] = t_.path_m;
      j["forward_m"] = forward_m;
      j["max_speed_m_s"] = t_.max_speed_m_s;
      j["final_speed_m_s"] = t_.truth_v_m_s;
      j["start_pose"] = pose(*t_.start_pose);
      j["final_pose"] = pose(t_.last_pose);
    } else {
      j["distance_m"] = nullptr;
    }
    fmt::print("{}\n", j.dump());
    return;
  }
  std::string truth = "no UGV_TRUTH received (firmware started with --no-truth?)";
  if (t_.start_pose) {
    truth = fmt::format(
        "drove {:.3f} m ({:+.3f} m forward), final pose ({:.3f}, {:.3f}) m, {:.3f} rad", t_.path_m,
        forward_m, t_.last_pose.x_m, t_.last_pose.y_m, WrapAngle(t_.last_pose.psi_rad));
  }
  fmt::print("teleop: {} keys in {:.1f} s, {}; {}, {}{}\n", keys_, duration_s, truth,
             t_.armed ? "armed" : "disarmed", StateName(t_.state),
             t_.failsafe_seen ? fmt::format(", failsafe seen: {}", t_.failsafe_text) : "");
}

int Session::Run() {
  terminal_ = ::isatty(STDIN_FILENO) != 0;
  status_line_ = terminal_ && ::isatty(STDOUT_FILENO) != 0;
  StartThreads();
  bool clean = true;
  try {
    Connect();
    CalibrateIfNeeded();
    Arm();
  } catch (...) {
    // Never leave the robot armed behind a failed start.
    if (armed_by_us_) Shutdown();
    throw;
  }
  {
    teleop::RawTerminal raw(STDIN_FILENO);
    Drive();
  }  // terminal restored before anything else is printed
  clean = Shutdown();
  StopThreads();
  PrintSummary(clean);
  if (!clean) {
    throw std::runtime_error(
        "the firmware did not confirm SYS_SAFE and disarmed: check it (shell `disarm`)");
  }
  return 0;
}


/// SIGINT/SIGTERM set a flag (the session then stops cleanly); the previous
/// handlers come back when this goes out of scope.
class SignalGuard {
 public:
  SignalGuard() {
    struct sigaction sa {};
    sa.sa_handler = OnTeleopSignal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~SignalGuard() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

const bool kRegistered = RegisterCommand({
    "teleop",
    "Drive the robot from the keyboard (MANUAL_CONTROL to the firmware's SYS_RUN_MANUAL)",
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
          "firmware reports it uncalibrated (the robot turns in place ~3 s), arms and selects\n"
          "SYS_RUN_MANUAL. On q, end of input or Ctrl-C: zero stick, SYS_SAFE, disarm.\n"
          "When stdin is not a terminal, its bytes are the keys (scripted input): the same keys "
          "and\n"
          "escape sequences, '.' waits 0.1 s, other bytes are ignored, end of input quits; a "
          "summary\n"
          "line (or with --json a JSON object) is printed at the end, e.g.\n"
          "  printf 'www..........  q' | ugv teleop --json");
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
      return [o]() {
        const host::SocketAddress local = host::ParseSocketAddress(o->udp_local, "--udp-local");
        const host::SocketAddress remote = host::ParseSocketAddress(o->udp_remote, "--udp-remote");
        mav::LinkConfig cfg;
        cfg.sysid = 255;   // a ground station
        cfg.compid = 190;  // MAV_COMP_ID_MISSIONPLANNER
        if (!o->key_file.empty()) cfg.key = firmware::host::ReadSigningKeyFile(o->key_file);
        host::UdpSocket socket(local, remote);
        g_interrupted.store(false);
        SignalGuard signals;
        Session session(*o, socket, cfg);
        return session.Run();
      };
    },
});

}  // namespace
}  // namespace ugv::cli
