// C++20 side of firmware_link.h: the project's MAVLink Link over the firmware
// layer's UdpSocket. No ROS header here.
#include "firmware_link.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/firmware/host/twin_hal.h"
#include "ugv/mavlink/link.h"

namespace ugv_bridge {
namespace mav = ugv::mavlink;
namespace host = ugv::firmware::host;
namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t SigningNow() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return mav::SigningTimestampFromUnixUs(static_cast<std::uint64_t>(us.count()));
}

mav::SecretKey ReadKey(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LinkError("signing key " + path + ": cannot open the file");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto key = mav::ParseHexKey(ss.str());
  if (!key)
    throw LinkError("signing key " + path +
                    ": expected the 32-byte secret as 64 hexadecimal characters");
  return *key;
}

std::uint8_t Byte(int v, const char* what) {
  if (v < 0 || v > 255)
    throw LinkError(std::string(what) + " = " + std::to_string(v) + " is not in 0..255");
  return static_cast<std::uint8_t>(v);
}

}  // namespace

std::string FwStateName(std::uint32_t m) {
  static const char* const kNames[] = {"SYS_INIT",          "SYS_STARTUP",        "SYS_SAFE",
                                       "SYS_RUN_AUTO",      "SYS_RUN_MANUAL",     "SYS_CALIBRATING",
                                       "SYS_FAILSAFE_LINK", "SYS_FAILSAFE_SENSOR", "SYS_FAILSAFE_STORAGE"};
  return m < std::size(kNames) ? kNames[m] : "state " + std::to_string(m);
}

std::string FwResultName(int r) {
  switch (r) {
    case kFwNoAck:
      return "no answer";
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
      return "result " + std::to_string(r);
  }
}

// ---- FirmwareSession ----------------------------------------------------------
struct FirmwareSession::Impl {
  Impl(const FirmwareLinkConfig& c, mav::LinkConfig lc, TelemetrySink* s)
      : config(c),
        socket(Translate(c.udp_local, "udp_local"), Translate(c.udp_remote, "udp_remote")),
        link(lc),
        sink(s) {}

  static host::SocketAddress Translate(const std::string& text, const char* what) {
    try {
      return host::ParseSocketAddress(text, what);
    } catch (const ugv::InputError& e) {
      throw LinkError(e.what());
    }
  }

  void Send(const mav::Message& m) {
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    std::lock_guard lock(send_mutex);
    const std::size_t n = link.Pack(m, SigningNow(), buf);
    if (socket.Send(std::span<const std::uint8_t>(buf.data(), n))) ++sent;
    last_send_ns.store(Clock::now().time_since_epoch().count());
  }

  void SendPwmLocked(double l, double r) {
    mav::SetActuatorControlTarget t;
    t.time_usec = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
            .count());
    t.controls[0] = static_cast<float>(l / 20000.0);
    t.controls[1] = static_cast<float>(r / 20000.0);
    t.group_mlx = 0;
    t.target_system = target_system;
    t.target_component = target_component;
    Send(t);
  }

  void ReceiveLoop(std::stop_token st) {
    std::array<std::uint8_t, 2048> buf{};
    while (!st.stop_requested()) {
      const long n = socket.Receive(buf, 20);
      if (n <= 0) continue;
      link.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)),
                   SigningNow(),
                   [this](const mav::FrameView& f, const mav::Message& m) { Handle(f, m); });
      std::lock_guard lock(state_mutex);
      stats = link.stats();
      parser = link.parser_stats();
    }
  }

  void Handle(const mav::FrameView& f, const mav::Message& m) {
    if (f.sysid != target_system) return;  // only the firmware's frames
    if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
      FwHeartbeat h{hb->custom_mode, hb->base_mode,
                    (hb->base_mode & mav::kModeFlagSafetyArmed) != 0};
      {
        std::lock_guard lock(state_mutex);
        heartbeat = h;
      }
      cv.notify_all();
      if (sink) sink->OnHeartbeat(h);
    } else if (const auto* ack = std::get_if<mav::CommandAck>(&m)) {
      {
        std::lock_guard lock(state_mutex);
        if (ack->command == pending_command) ack_result = ack->result;
      }
      cv.notify_all();
    } else if (const auto* imu = std::get_if<mav::HighresImu>(&m)) {
      FwImu o;
      o.time_us = imu->time_usec;
      for (std::size_t i = 0; i < 3; ++i) {
        o.gyro_rad_s[i] = imu->gyro_rad_s[i];
        o.accel_m_s2[i] = imu->acc_m_s2[i];
        o.mag_ut[i] = 100.0 * static_cast<double>(imu->mag_gauss[i]);  // gauss -> uT
      }
      if (sink) sink->OnImu(o);
    } else if (const auto* wd = std::get_if<mav::WheelDistance>(&m)) {
      if (wd->count < 2) return;
      if (sink) sink->OnWheelDistance({wd->time_usec, wd->distance_m[0], wd->distance_m[1]});
    } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
      const bool cal = mh->calibrated != 0 && std::isfinite(mh->heading_rad);
      {
        std::lock_guard lock(state_mutex);
        mag_calibrated = cal;
      }
      cv.notify_all();
      if (sink) sink->OnMagHeading({mh->time_usec, static_cast<double>(mh->heading_rad), cal});
    } else if (const auto* t = std::get_if<mav::UgvTruth>(&m)) {
      if (sink)
        sink->OnTruth({t->time_usec, t->x_m, t->y_m, t->psi_rad, t->v_m_s, t->omega_rad_s,
                       t->omega_left_rad_s, t->omega_right_rad_s});
    } else if (const auto* s = std::get_if<mav::Statustext>(&m)) {
      // Chunked texts (MAVLink 2 id/chunk_seq) reach the sink whole.
      for (const auto& text : texts.Add(f.sysid, f.compid, *s)) {
        if (sink) sink->OnStatusText(text.severity, text.text);
      }
    }
  }

  void TickLoop(std::stop_token st) {
    auto next_heartbeat = Clock::now();
    while (!st.stop_requested()) {
      const auto now = Clock::now();
      if (now >= next_heartbeat) {
        mav::Heartbeat hb;
        hb.type = mav::kMavTypeOnboardController;
        hb.autopilot = mav::kMavAutopilotInvalid;
        hb.system_status = mav::kMavStateActive;
        Send(hb);
        next_heartbeat += std::chrono::seconds(1);
      }
      {
        std::unique_lock lock(cmd_mutex);
        const std::chrono::duration<double> quiet =
            now - Clock::time_point(Clock::duration(last_send_ns.load()));
        if (driving && quiet.count() >= config.keepalive_period_s) {
          const std::chrono::duration<double> age = now - cmd_time;
          const bool fresh = have_cmd && age.count() <= config.command_timeout_s;
          SendPwmLocked(fresh ? cmd_left : 0.0, fresh ? cmd_right : 0.0);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  FirmwareLinkConfig config;
  host::UdpSocket socket;
  mav::Link link;
  mav::StatustextAssembler texts;  ///< used by the receiving thread only
  TelemetrySink* sink;
  std::uint8_t target_system = 1, target_component = 1;

  std::mutex send_mutex;  // Link::Pack
  std::atomic<Clock::rep> last_send_ns{0};
  std::atomic<std::uint64_t> sent{0};

  std::mutex cmd_mutex;  // the command and the keep-alive
  bool driving = false, have_cmd = false;
  double cmd_left = 0.0, cmd_right = 0.0;
  Clock::time_point cmd_time{};

  mutable std::mutex state_mutex;
  std::condition_variable cv;
  std::optional<FwHeartbeat> heartbeat;
  std::optional<bool> mag_calibrated;
  int pending_command = -1;
  int ack_result = kFwNoAck;
  mav::LinkStats stats;
  mav::ParserStats parser;

  std::mutex command_mutex;  // one COMMAND_LONG in flight
  std::jthread rx, tick;
};

FirmwareSession::FirmwareSession(const FirmwareLinkConfig& c, TelemetrySink* sink) {
  mav::LinkConfig lc;
  lc.sysid = Byte(c.sysid, "sysid");
  lc.compid = Byte(c.compid, "compid");
  if (!c.signing_key_file.empty()) lc.key = ReadKey(c.signing_key_file);
  if (c.require_signing && !lc.key) throw LinkError("require_signing needs a signing key file");
  lc.require_signing = c.require_signing;
  if (!(c.keepalive_period_s > 0 && c.keepalive_period_s < 0.5))
    throw LinkError("keepalive_period = " + std::to_string(c.keepalive_period_s) +
                    " s must be in (0, 0.5) (the firmware's link-loss timeout is 0.5 s)");
  if (!(c.command_timeout_s > 0)) throw LinkError("command_timeout must be > 0");
  impl_ = std::make_unique<Impl>(c, lc, sink);
  impl_->target_system = Byte(c.target_system, "target_system");
  impl_->target_component = Byte(c.target_component, "target_component");
  impl_->rx = std::jthread([this](std::stop_token st) { impl_->ReceiveLoop(st); });
  impl_->tick = std::jthread([this](std::stop_token st) { impl_->TickLoop(st); });
}

FirmwareSession::~FirmwareSession() {
  impl_->tick.request_stop();
  impl_->rx.request_stop();
  if (impl_->tick.joinable()) impl_->tick.join();
  if (impl_->rx.joinable()) impl_->rx.join();
}

std::optional<FwHeartbeat> FirmwareSession::WaitForHeartbeat(double timeout_s) {
  std::unique_lock lock(impl_->state_mutex);
  impl_->cv.wait_for(lock, std::chrono::duration<double>(timeout_s),
                     [&] { return impl_->heartbeat.has_value(); });
  return impl_->heartbeat;
}

std::optional<FwHeartbeat> FirmwareSession::last_heartbeat() const {
  std::lock_guard lock(impl_->state_mutex);
  return impl_->heartbeat;
}

std::optional<bool> FirmwareSession::WaitForMagStatus(double timeout_s) {
  std::unique_lock lock(impl_->state_mutex);
  impl_->cv.wait_for(lock, std::chrono::duration<double>(timeout_s),
                     [&] { return impl_->mag_calibrated.has_value(); });
  return impl_->mag_calibrated;
}

bool FirmwareSession::WaitForCalibrated(double timeout_s) {
  std::unique_lock lock(impl_->state_mutex);
  return impl_->cv.wait_for(lock, std::chrono::duration<double>(timeout_s),
                            [&] { return impl_->mag_calibrated.value_or(false); });
}

int FirmwareSession::Command(std::uint16_t command, const std::array<float, 7>& params,
                             double ack_timeout_s, int attempts) {
  std::lock_guard one(impl_->command_mutex);
  mav::CommandLong c;
  c.command = command;
  c.param = params;
  c.target_system = impl_->target_system;
  c.target_component = impl_->target_component;
  for (int k = 0; k < attempts; ++k) {
    {
      std::lock_guard lock(impl_->state_mutex);
      impl_->pending_command = command;
      impl_->ack_result = kFwNoAck;
    }
    c.confirmation = static_cast<std::uint8_t>(k);
    impl_->Send(c);
    std::unique_lock lock(impl_->state_mutex);
    if (impl_->cv.wait_for(lock, std::chrono::duration<double>(ack_timeout_s),
                           [&] { return impl_->ack_result != kFwNoAck; })) {
      impl_->pending_command = -1;
      return impl_->ack_result;
    }
  }
  std::lock_guard lock(impl_->state_mutex);
  impl_->pending_command = -1;
  return kFwNoAck;
}

int FirmwareSession::Arm(bool arm, double t, int n) {
  return Command(mav::kCmdComponentArmDisarm, {arm ? 1.0f : 0.0f, 0, 0, 0, 0, 0, 0}, t, n);
}

int FirmwareSession::SetMode(std::uint32_t custom_mode, double t, int n) {
  return Command(mav::kCmdDoSetMode,
                 {static_cast<float>(mav::kModeFlagCustomModeEnabled),
                  static_cast<float>(custom_mode), 0, 0, 0, 0, 0},
                 t, n);
}

int FirmwareSession::CalibrateMagnetometer() {
  return Command(mav::kCmdPreflightCalibration, {0, 1, 0, 0, 0, 0, 0});
}

void FirmwareSession::SendPwm(double l, double r) {
  std::lock_guard lock(impl_->cmd_mutex);
  impl_->cmd_left = l;
  impl_->cmd_right = r;
  impl_->cmd_time = Clock::now();
  impl_->have_cmd = true;
  impl_->SendPwmLocked(l, r);
}

void FirmwareSession::SetDriving(bool driving) {
  std::lock_guard lock(impl_->cmd_mutex);
  impl_->driving = driving;
}

LinkCounters FirmwareSession::counters() const {
  std::lock_guard lock(impl_->state_mutex);
  LinkCounters c;
  c.accepted = impl_->stats.accepted;
  c.bad_checksum = impl_->parser.bad_checksum;
  c.dropped_unsigned = impl_->stats.dropped_unsigned;
  c.dropped_bad_signature = impl_->stats.dropped_bad_signature;
  c.sent = impl_->sent.load();
  return c;
}

// ---- WheelSpeedEstimator --------------------------------------------------------
WheelSpeedEstimator::WheelSpeedEstimator(double wheel_radius_m, double period_s)
    : r_m_(wheel_radius_m), period_s_(period_s) {
  if (!(wheel_radius_m > 0))
    throw LinkError("wheel_radius = " + std::to_string(wheel_radius_m) + " m must be > 0");
  if (!(period_s > 0))
    throw LinkError("odom_period = " + std::to_string(period_s) + " s must be > 0");
}

void WheelSpeedEstimator::Reset() { have_ = false; }

std::optional<WheelSpeedEstimator::Speeds> WheelSpeedEstimator::Update(std::uint64_t t_us,
                                                                       double l_m, double r_m) {
  if (!std::isfinite(l_m) || !std::isfinite(r_m)) return std::nullopt;
  if (!have_ ||
      t_us < t0_us_) {  // first sample, or the firmware restarted (time since boot went back)
    have_ = true;
    t0_us_ = t_us;
    left0_m_ = l_m;
    right0_m_ = r_m;
    return std::nullopt;
  }
  const double dt_s = 1e-6 * static_cast<double>(t_us - t0_us_);
  if (dt_s < period_s_ - 1e-3) return std::nullopt;  // 1 ms slack: telemetry ticks are not exact
  Speeds s{(l_m - left0_m_) / dt_s / r_m_, (r_m - right0_m_) / dt_s / r_m_, dt_s};
  t0_us_ = t_us;
  left0_m_ = l_m;
  right0_m_ = r_m;
  return s;
}

// ---- MissionFrame ------------------------------------------------------------------
MissionFrame::MissionFrame(const Pose2d& start, std::optional<double> psi_north_rad)
    : start_(start),
      psi_north_rad_(psi_north_rad.value_or(0.0)),
      fixed_north_(psi_north_rad.has_value()) {}

void MissionFrame::Anchor(const std::optional<Pose2d>& truth_now, double heading_now_rad) {
  have_truth_anchor_ = truth_now.has_value();
  if (truth_now) anchor_ = *truth_now;
  if (!fixed_north_) psi_north_rad_ = ugv::WrapAngle(start_.psi_rad - heading_now_rad);
}

MissionFrame::Pose2d MissionFrame::Truth(const Pose2d& p) const {
  if (!have_truth_anchor_) return p;
  // anchor^-1 (+) p: p relative to the anchor pose; then placed at the start pose.
  const double dx = p.x_m - anchor_.x_m, dy = p.y_m - anchor_.y_m;
  const double ca = std::cos(anchor_.psi_rad), sa = std::sin(anchor_.psi_rad);
  const double rx = ca * dx + sa * dy, ry = -sa * dx + ca * dy;
  const double cs = std::cos(start_.psi_rad), ss = std::sin(start_.psi_rad);
  return {start_.x_m + cs * rx - ss * ry, start_.y_m + ss * rx + cs * ry,
          ugv::WrapAngle(start_.psi_rad + p.psi_rad - anchor_.psi_rad)};
}

double MissionFrame::Heading(double heading_rad) const {
  return ugv::WrapAngle(heading_rad + psi_north_rad_);
}

}  // namespace ugv_bridge
