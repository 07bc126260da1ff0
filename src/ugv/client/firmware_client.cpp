#include "ugv/client/firmware_client.h"

#include <fmt/format.h>

#include <algorithm>

#include "ugv/core/error.h"

namespace ugv::client {
namespace mav = ugv::mavlink;
using mav::SystemMode;

namespace {

SteadyClock::duration Duration(double s) {
  return std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s));
}

// PWM as SET_ACTUATOR_CONTROL_TARGET's controls (docs/firmware.md: controls = PWM / 20000).
constexpr double kPwmFullScale_us = 20000.0;

// The same drive command with zero effort.
void ZeroDrive(mav::Message* m) {
  if (auto* a = std::get_if<mav::SetActuatorControlTarget>(m)) a->controls = {};
  if (auto* mc = std::get_if<mav::ManualControl>(m)) mc->x = mc->y = mc->z = mc->r = 0;
}

}  // namespace

std::uint64_t SigningNow() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return mav::SigningTimestampFromUnixUs(static_cast<std::uint64_t>(us.count()));
}

double Telemetry::SecondsSinceMessage() const {
  if (!any_message) return std::numeric_limits<double>::infinity();
  return std::chrono::duration<double>(SteadyClock::now() - last_message).count();
}

std::string ResultName(const std::optional<std::uint8_t>& r) {
  if (!r) return "no answer";
  switch (*r) {
    case mav::kResultAccepted:
      return "ACCEPTED";
    case mav::kResultTemporarilyRejected:
      return "TEMPORARILY_REJECTED";
    case mav::kResultDenied:
      return "DENIED";
    case mav::kResultUnsupported:
      return "UNSUPPORTED";
    case mav::kResultFailed:
      return "FAILED";
    case mav::kResultInProgress:
      return "IN_PROGRESS";
    default:
      return fmt::format("result {}", *r);
  }
}

FirmwareClient::FirmwareClient(io::DatagramSocket& socket, FirmwareClientConfig config,
                               MessageHandler on_message, TextHandler on_text)
    : socket_(socket),
      config_(std::move(config)),
      on_message_(std::move(on_message)),
      on_text_(std::move(on_text)),
      link_(config_.link),
      wheels_(config_.wheel_radius_m > 0 ? config_.wheel_radius_m : 1.0,
              std::max(0.0, config_.wheel_speed_period_s)) {
  const FirmwareClientConfig& c = config_;
  if (c.link.require_signing && !c.link.key)
    throw InputError("requiring signed frames needs a signing key");
  if (!(c.keepalive_period_s > 0 && c.keepalive_period_s < 0.5))
    throw InputError(fmt::format(
        "keep-alive period {} s must be in (0, 0.5): the firmware's link timeout is 0.5 s",
        c.keepalive_period_s));
  if (!(c.command_timeout_s > 0))
    throw InputError(fmt::format("command timeout {} s must be > 0", c.command_timeout_s));
  if (!(c.heartbeat_period_s > 0 && std::isfinite(c.heartbeat_period_s)))
    throw InputError(fmt::format("heartbeat period {} s must be > 0", c.heartbeat_period_s));
  if (!(c.ack_timeout_s > 0 && std::isfinite(c.ack_timeout_s)) || c.command_attempts < 1)
    throw InputError("a command needs an ACK timeout > 0 s and at least one attempt");
  if (!(c.wheel_radius_m > 0 && std::isfinite(c.wheel_radius_m)))
    throw InputError(fmt::format("wheel radius {} m must be > 0", c.wheel_radius_m));
  rx_ = std::jthread([this](std::stop_token st) { ReceiveLoop(st); });
  tick_ = std::jthread([this](std::stop_token st) { TickLoop(st); });
}

FirmwareClient::~FirmwareClient() {
  for (std::jthread* th : {&tick_, &rx_}) {
    th->request_stop();
    if (th->joinable()) th->join();
  }
}

// --- Receiving. ---

void FirmwareClient::ReceiveLoop(const std::stop_token& st) {
  std::array<std::uint8_t, 2048> buf{};
  while (!st.stop_requested()) {
    const long n = socket_.Receive(buf, 20);
    if (n <= 0) continue;
    link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)),
                  SigningNow(), [this](const mav::FrameView& f, const mav::Message& m) {
                    if (f.sysid == config_.target_system) Handle(f, m);
                  });
    std::lock_guard lock(mutex_);
    stats_ = link_.stats();
    parser_ = link_.parser_stats();
  }
}

void FirmwareClient::Handle(const mav::FrameView& f, const mav::Message& m) {
  std::vector<mav::StatustextAssembler::Text> texts;
  if (const auto* st = std::get_if<mav::Statustext>(&m)) texts = texts_.Add(f.sysid, f.compid, *st);
  std::optional<WheelSpeeds> wheels;
  if (const auto* wd = std::get_if<mav::WheelDistance>(&m); wd != nullptr && wd->count >= 2)
    wheels = wheels_.Update(wd->time_usec, wd->distance_m[0], wd->distance_m[1]);
  {
    std::lock_guard lock(mutex_);
    Telemetry& t = t_;
    t.any_message = true;
    t.last_message = SteadyClock::now();
    if (f.is_signed()) t.signed_frames = true;
    if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
      t.heartbeat = true;
      ++t.heartbeats;
      t.last_heartbeat = t.last_message;
      t.mode = hb->custom_mode;
      t.armed = (hb->base_mode & mav::kModeFlagSafetyArmed) != 0;
      t.system_status = hb->system_status;
      if (mav::IsFailureCustomMode(hb->custom_mode)) {
        if (!t.failure_seen) t.failure_text = mav::CustomModeName(hb->custom_mode);
        t.failure_seen = true;
      }
    } else if (const auto* ack = std::get_if<mav::CommandAck>(&m)) {
      auto& slot = acks_[ack->command];
      slot = {ack->result, slot.second + 1};
    } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
      t.mag_calibrated = mh->calibrated != 0 && std::isfinite(mh->heading_rad);
      if (*t.mag_calibrated) t.mag_heading_rad = mh->heading_rad;
    } else if (const auto* wd = std::get_if<mav::WheelDistance>(&m);
               wd != nullptr && wd->count >= 2) {
      t.wheel_distance =
          WheelDistanceSample{wd->time_usec, wd->distance_m[0], wd->distance_m[1], t.last_message};
    } else if (const auto* tr = std::get_if<mav::UgvTruth>(&m)) {
      TruthTelemetry x;
      x.time_us = tr->time_usec;
      x.pose = {tr->x_m, tr->y_m, tr->psi_rad};
      x.v_m_s = tr->v_m_s;
      x.omega_rad_s = tr->omega_rad_s;
      x.omega_left_rad_s = tr->omega_left_rad_s;
      x.omega_right_rad_s = tr->omega_right_rad_s;
      t.truth = x;
    }
    if (wheels) t.wheels = wheels;
    for (const auto& text : texts) {
      t.statustext = text.text;
      ++t.statustexts;
      if (text.text.rfind("FAILSAFE", 0) == 0) {
        t.failure_seen = true;
        t.failure_text = text.text;
      }
    }
  }
  changed_.notify_all();
  if (on_message_) on_message_(f, m);
  if (on_text_) {
    for (const auto& text : texts) on_text_(text.severity, text.text);
  }
}

Telemetry FirmwareClient::telemetry() const {
  std::lock_guard lock(mutex_);
  return t_;
}

bool FirmwareClient::WaitFor(const std::function<bool(const Telemetry&)>& pred, double timeout_s,
                             bool interruptible) {
  const auto end = SteadyClock::now() + Duration(std::min(timeout_s, 1e6));
  std::unique_lock lock(mutex_);
  while (!pred(t_)) {
    if (interruptible && stop_requested()) return false;
    if (SteadyClock::now() >= end) return false;
    // Wake up now and then to see the stop flag even when no telemetry arrives.
    changed_.wait_until(lock, std::min(end, SteadyClock::now() + std::chrono::milliseconds(50)));
  }
  return true;
}

// --- Sending. ---

void FirmwareClient::Send(const mav::Message& m) {
  std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
  std::lock_guard lock(send_mutex_);
  const std::size_t n = link_.Pack(m, SigningNow(), buf);
  if (socket_.Send(std::span<const std::uint8_t>(buf.data(), n))) ++sent_;
}

void FirmwareClient::SendDrive(const mav::Message& m, bool zero) {
  mav::Message out = m;
  if (zero) {
    ZeroDrive(&out);
    // A stop is never scheduled.
    if (auto* a = std::get_if<mav::SetActuatorControlTarget>(&out)) a->time_usec = 0;
  }
  Send(out);
}

void FirmwareClient::SendPwm(double l, double r, std::uint64_t at_uptime_us) {
  mav::SetActuatorControlTarget a;
  a.time_usec = at_uptime_us;
  a.controls[0] = static_cast<float>(l / kPwmFullScale_us);
  a.controls[1] = static_cast<float>(r / kPwmFullScale_us);
  a.group_mlx = 0;
  a.target_system = config_.target_system;
  a.target_component = config_.target_component;
  std::lock_guard lock(drive_mutex_);
  drive_ = a;
  drive_at_ = drive_sent_at_ = SteadyClock::now();
  SendDrive(*drive_, false);
}

void FirmwareClient::SendManualControl(std::int16_t x, std::int16_t r) {
  mav::ManualControl mc;
  mc.x = x;
  mc.r = r;
  mc.target = config_.target_system;
  std::lock_guard lock(drive_mutex_);
  drive_ = mc;
  drive_at_ = drive_sent_at_ = SteadyClock::now();
  SendDrive(*drive_, false);
}

void FirmwareClient::SetKeepAlive(bool on) {
  std::lock_guard lock(drive_mutex_);
  keepalive_ = on;
}

void FirmwareClient::TickLoop(const std::stop_token& st) {
  auto next_heartbeat = SteadyClock::now();
  const auto keepalive = Duration(config_.keepalive_period_s);
  while (!st.stop_requested()) {
    const auto now = SteadyClock::now();
    if (now >= next_heartbeat) {
      mav::Heartbeat hb;
      hb.type = config_.heartbeat_type;
      hb.autopilot = mav::kMavAutopilotInvalid;
      hb.system_status = mav::kMavStateActive;
      Send(hb);
      next_heartbeat += Duration(config_.heartbeat_period_s);
      if (next_heartbeat < now) next_heartbeat = now + Duration(config_.heartbeat_period_s);
    }
    auto wake = next_heartbeat;
    {
      std::lock_guard lock(drive_mutex_);
      if (keepalive_ && drive_) {
        if (now - drive_sent_at_ >= keepalive) {
          const bool stale =
              std::chrono::duration<double>(now - drive_at_).count() > config_.command_timeout_s;
          SendDrive(*drive_, stale);
          drive_sent_at_ = now;
        }
        wake = std::min(wake, drive_sent_at_ + keepalive);
      }
    }
    // Short naps: SendPwm from another thread moves the next keep-alive later.
    std::this_thread::sleep_until(
        std::min(wake, SteadyClock::now() + std::chrono::milliseconds(20)));
  }
}

ClientCounters FirmwareClient::counters() const {
  std::lock_guard lock(mutex_);
  ClientCounters c;
  c.accepted = stats_.accepted;
  c.bad_checksum = parser_.bad_checksum;
  c.dropped_unsigned = stats_.dropped_unsigned;
  c.dropped_bad_signature = stats_.dropped_bad_signature;
  c.sent = sent_.load();
  return c;
}

// --- Commands. ---

std::string FirmwareClient::NoAck(const std::string& what) const {
  std::string hint;
  if (!config_.link.key && telemetry().signed_frames)
    hint =
        ": the firmware signs its frames and may require signed commands (give this end the "
        "signing key)";
  return fmt::format("no COMMAND_ACK for {}{}", what, hint);
}

CommandResult FirmwareClient::Command(std::uint16_t command, const std::array<float, 7>& params,
                                      const std::string& what, double ack_timeout_s, int attempts) {
  if (ack_timeout_s <= 0) ack_timeout_s = config_.ack_timeout_s;
  if (attempts <= 0) attempts = config_.command_attempts;
  std::lock_guard one(command_mutex_);
  mav::CommandLong c;
  c.command = command;
  c.param = params;
  c.target_system = config_.target_system;
  c.target_component = config_.target_component;
  CommandResult out;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    std::uint64_t acks_before = 0, texts_before = 0;
    {
      std::lock_guard lock(mutex_);
      acks_before = acks_[command].second;
      texts_before = t_.statustexts;
    }
    c.confirmation = static_cast<std::uint8_t>(std::min(attempt, 255));
    Send(c);
    bool acked = false;
    {
      std::unique_lock lock(mutex_);
      acked = changed_.wait_for(lock, std::chrono::duration<double>(ack_timeout_s),
                                [&] { return acks_[command].second > acks_before; });
      if (acked) out.result = acks_[command].first;
    }
    if (!acked) continue;
    if (!out.accepted()) {
      // The firmware queues the STATUSTEXT with its reason right after the ACK.
      WaitFor([&](const Telemetry& t) { return t.statustexts > texts_before; }, 0.5, false);
      std::lock_guard lock(mutex_);
      out.reason = t_.statustexts > texts_before
                       ? t_.statustext
                       : fmt::format("COMMAND_ACK result {}", *out.result);
    }
    return out;
  }
  out.reason = NoAck(what);
  return out;
}

CommandResult FirmwareClient::Arm(bool arm, double t, int n) {
  return Command(mav::kCmdComponentArmDisarm, {arm ? 1.0f : 0.0f, 0, 0, 0, 0, 0, 0},
                 arm ? "arming (COMMAND_LONG 400)" : "disarming (COMMAND_LONG 400)", t, n);
}

CommandResult FirmwareClient::SetMode(SystemMode mode, double t, int n) {
  return Command(mav::kCmdDoSetMode,
                 {static_cast<float>(mav::kModeFlagCustomModeEnabled),
                  static_cast<float>(mav::ToCustomMode(mode)), 0, 0, 0, 0, 0},
                 fmt::format("selecting {} (COMMAND_LONG 176)", mav::SystemModeName(mode)), t, n);
}

CommandResult FirmwareClient::CalibrateMagnetometer() {
  return Command(mav::kCmdPreflightCalibration, {0, 1, 0, 0, 0, 0, 0},
                 "the magnetometer calibration (COMMAND_LONG 241)");
}

// --- Sequences. ---

StartResult FirmwareClient::Start(const StartOptions& o) {
  StartResult res;
  auto fail = [&](std::string failure, std::string message) {
    res.failure = stop_requested() ? "interrupted" : std::move(failure);
    res.message = stop_requested() ? "interrupted" : std::move(message);
    return res;
  };
  // 1. The firmware's heartbeat and a first magnetometer report.
  if (!WaitFor([](const Telemetry& t) { return t.heartbeat; }, o.link_wait_s))
    return fail("no-link", fmt::format("no HEARTBEAT from the firmware (system {}) within {:.1f} s",
                                       config_.target_system, o.link_wait_s));
  if (!WaitFor([](const Telemetry& t) { return t.mag_calibrated.has_value(); }, o.link_wait_s))
    return fail("no-link",
                fmt::format("no UGV_MAG_HEADING from the firmware within {:.1f} s", o.link_wait_s));
  // 2. A firmware still starting up refuses everything: wait until it is past it.
  WaitFor(
      [](const Telemetry& t) {
        return !t.InMode(SystemMode::kInit) && !t.InMode(SystemMode::kStartup);
      },
      o.startup_wait_s);
  if (stop_requested()) return fail("interrupted", "interrupted");
  // 3. Magnetometer calibration when the firmware has none (arming requires it).
  if (o.calibrate && !telemetry().mag_calibrated.value_or(false)) {
    if (o.progress) o.progress("magnetometer uncalibrated: calibrating (the robot turns in place)");
    const std::uint64_t texts_before = telemetry().statustexts;
    const CommandResult r = CalibrateMagnetometer();
    if (!r.accepted()) return fail("calibration-failed", r.reason);
    std::string failed;
    const bool done = WaitFor(
        [&](const Telemetry& t) {
          if (t.statustexts > texts_before && t.statustext.rfind("calibration failed", 0) == 0) {
            failed = t.statustext;
            return true;
          }
          return t.mag_calibrated.value_or(false) && t.InMode(SystemMode::kSafe);
        },
        o.calibration_timeout_s);
    if (!failed.empty()) return fail("calibration-failed", failed);
    if (!done)
      return fail("calibration-failed",
                  fmt::format("the magnetometer calibration did not finish within {:.0f} s",
                              o.calibration_timeout_s));
    const Telemetry t = telemetry();
    res.calibrated_here = true;
    res.calibration_message =
        t.statustext.rfind("calibration done", 0) == 0 ? t.statustext : "calibration done";
    if (o.progress) o.progress(res.calibration_message);
    // The turn ends with the robot still coasting: let it come to rest.
    WaitFor([](const Telemetry&) { return false; }, o.settle_s);
    if (stop_requested()) return fail("interrupted", "interrupted");
  }
  // 4. Arm, the caller's hook, the mode.
  const CommandResult armed = Arm(true);
  if (!armed.accepted()) return fail("arming-refused", armed.reason);
  res.armed = true;
  if (o.on_armed) o.on_armed();
  const CommandResult mode = SetMode(o.mode);
  if (!mode.accepted()) return fail("mode-refused", mode.reason);
  // The ACK says the firmware switched; its next HEARTBEAT shows it.
  WaitFor([&](const Telemetry& t) { return t.armed && t.InMode(o.mode); },
          1.5 * config_.heartbeat_period_s, false);
  return res;
}

StopResult FirmwareClient::Stop(double ack_timeout_s, int attempts) {
  StopResult res;
  // Zero the drive command first (and tell the firmware at once); the zero
  // keep-alive goes on until SYS_SAFE, so the link stays up meanwhile.
  {
    std::lock_guard lock(drive_mutex_);
    if (drive_) {
      ZeroDrive(&*drive_);
      drive_at_ = drive_sent_at_ = SteadyClock::now();
      SendDrive(*drive_, false);
    }
  }
  res.safe = SetMode(SystemMode::kSafe, ack_timeout_s, attempts);
  SetKeepAlive(false);
  res.in_failure = mav::IsFailureCustomMode(telemetry().mode);
  res.disarm = Arm(false, ack_timeout_s, attempts);
  // What the firmware says after the disarm: its next HEARTBEAT.
  const std::uint64_t hb_before = telemetry().heartbeats;
  if (res.disarm.result)
    WaitFor([&](const Telemetry& t) { return t.heartbeats > hb_before; },
            1.5 * config_.heartbeat_period_s, false);
  res.armed_after = telemetry().armed;
  // A failure state has stopped the motors and disarmed already; it leaves to
  // SYS_SAFE by itself (docs/firmware.md), so a refused SYS_SAFE is no fault there.
  res.ok = (res.safe.accepted() || (res.safe.result && res.in_failure)) && res.disarm.accepted() &&
           !res.armed_after;
  return res;
}

}  // namespace ugv::client
