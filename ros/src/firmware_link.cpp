// C++20 side of firmware_link.h: the project's firmware client over a UDP socket,
// with its telemetry turned into plain values. No ROS header here.
#include "firmware_link.h"

#include <cmath>
#include <mutex>

#include "ugv/client/firmware_client.h"
#include "ugv/client/mission_frame.h"
#include "ugv/core/error.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"

namespace ugv_bridge {
namespace mav = ugv::mavlink;
namespace client = ugv::client;
namespace {

std::uint8_t Byte(int v, const char* what) {
  if (v < 0 || v > 255)
    throw LinkError(std::string(what) + " = " + std::to_string(v) + " is not in 0..255");
  return static_cast<std::uint8_t>(v);
}

int ResultCode(const client::CommandResult& r) {
  return r.result ? static_cast<int>(*r.result) : kFwNoAck;
}

client::FirmwareClientConfig ClientConfig(const FirmwareLinkConfig& c) {
  client::FirmwareClientConfig cc;
  cc.link.sysid = Byte(c.sysid, "sysid");
  cc.link.compid = Byte(c.compid, "compid");
  if (!c.signing_key_file.empty())
    cc.link.key = ugv::io::ReadSigningKeyFile(c.signing_key_file, "signing_key_file");
  if (c.require_signing && !cc.link.key)
    throw LinkError("require_signing needs a signing key file");
  cc.link.require_signing = c.require_signing;
  cc.target_system = Byte(c.target_system, "target_system");
  cc.target_component = Byte(c.target_component, "target_component");
  cc.heartbeat_type = mav::kMavTypeOnboardController;
  if (!(c.keepalive_period_s > 0 && c.keepalive_period_s < 0.5))
    throw LinkError("keepalive_period = " + std::to_string(c.keepalive_period_s) +
                    " s must be in (0, 0.5) (the firmware's link-loss timeout is 0.5 s)");
  if (!(c.command_timeout_s > 0)) throw LinkError("command_timeout must be > 0");
  cc.keepalive_period_s = c.keepalive_period_s;
  cc.command_timeout_s = c.command_timeout_s;
  cc.stop = c.stop;
  return cc;
}

}  // namespace

std::string FwStateName(std::uint32_t m) { return mav::CustomModeName(m); }

std::string FwResultName(int r) {
  return client::ResultName(r < 0 ? std::nullopt
                                  : std::optional<std::uint8_t>(static_cast<std::uint8_t>(r)));
}

// ---- FirmwareSession ----------------------------------------------------------
struct FirmwareSession::Impl {
  Impl(const FirmwareLinkConfig& c, client::FirmwareClientConfig cc, TelemetrySink* s)
      : socket(Address(c.udp_local, "udp_local"), Address(c.udp_remote, "udp_remote"), "udp_local"),
        sink(s),
        client(
            socket, std::move(cc),
            [this](const mav::FrameView&, const mav::Message& m) { Handle(m); },
            [this](std::uint8_t severity, const std::string& text) {
              if (sink) sink->OnStatusText(severity, text);
            }) {}

  static ugv::io::SocketAddress Address(const std::string& text, const char* what) {
    return ugv::io::ParseSocketAddress(text, what);
  }

  // Receive thread: the decoded telemetry as plain values.
  void Handle(const mav::Message& m) {
    if (!sink) return;
    if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
      sink->OnHeartbeat(
          {hb->custom_mode, hb->base_mode, (hb->base_mode & mav::kModeFlagSafetyArmed) != 0});
    } else if (const auto* imu = std::get_if<mav::HighresImu>(&m)) {
      FwImu o;
      o.time_us = imu->time_usec;
      for (std::size_t i = 0; i < 3; ++i) {
        o.gyro_rad_s[i] = imu->gyro_rad_s[i];
        o.accel_m_s2[i] = imu->acc_m_s2[i];
        o.mag_ut[i] = 100.0 * static_cast<double>(imu->mag_gauss[i]);  // gauss -> uT
      }
      sink->OnImu(o);
    } else if (const auto* wd = std::get_if<mav::WheelDistance>(&m)) {
      if (wd->count >= 2)
        sink->OnWheelDistance({wd->time_usec, wd->distance_m[0], wd->distance_m[1]});
    } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
      const bool cal = mh->calibrated != 0 && std::isfinite(mh->heading_rad);
      sink->OnMagHeading({mh->time_usec, static_cast<double>(mh->heading_rad), cal});
    } else if (const auto* t = std::get_if<mav::UgvTruth>(&m)) {
      sink->OnTruth({t->time_usec, t->x_m, t->y_m, t->psi_rad, t->v_m_s, t->omega_rad_s,
                     t->omega_left_rad_s, t->omega_right_rad_s});
    }
  }

  ugv::io::UdpSocket socket;
  TelemetrySink* sink;
  client::FirmwareClient client;  // last: its threads call Handle
};

FirmwareSession::FirmwareSession(const FirmwareLinkConfig& c, TelemetrySink* sink) {
  try {
    impl_ = std::make_unique<Impl>(c, ClientConfig(c), sink);
  } catch (const ugv::InputError& e) {
    throw LinkError(e.what());
  }
}

FirmwareSession::~FirmwareSession() = default;

FwStartResult FirmwareSession::Start(const FwStartOptions& o) {
  client::StartOptions so;
  so.mode = mav::SystemMode::kRunAuto;
  so.link_wait_s = o.connect_timeout_s;
  so.calibration_timeout_s = o.calibration_timeout_s;
  so.settle_s = o.settle_time_s;
  so.progress = o.progress;
  so.on_armed = [&] {
    impl_->client.SendPwm(0.0, 0.0);
    impl_->client.SetKeepAlive(true);
    if (o.on_armed) o.on_armed();
  };
  const client::StartResult r = impl_->client.Start(so);
  FwStartResult out;
  out.ok = r.ok();
  out.failure = r.failure;
  out.message = r.message;
  out.calibrated_here = r.calibrated_here;
  if (!r.ok() && r.armed) impl_->client.Stop(0.3, 2);  // never leave it armed behind a refused mode
  return out;
}

FwStopResult FirmwareSession::Stop(double ack_timeout_s, int attempts) {
  const client::StopResult r = impl_->client.Stop(ack_timeout_s, attempts);
  FwStopResult out;
  out.safe = ResultCode(r.safe);
  out.disarm = ResultCode(r.disarm);
  out.ok = r.ok;
  return out;
}

void FirmwareSession::SendPwm(double l, double r) { impl_->client.SendPwm(l, r); }

LinkCounters FirmwareSession::counters() const {
  const client::ClientCounters c = impl_->client.counters();
  LinkCounters out;
  out.accepted = c.accepted;
  out.bad_checksum = c.bad_checksum;
  out.dropped_unsigned = c.dropped_unsigned;
  out.dropped_bad_signature = c.dropped_bad_signature;
  out.sent = c.sent;
  return out;
}

// ---- MissionFrame ------------------------------------------------------------------
struct MissionFrame::Impl {
  client::MissionFrame frame;
};

MissionFrame::MissionFrame(const Pose2d& start, std::optional<double> psi_north_rad)
    : impl_(std::make_unique<Impl>(
          Impl{client::MissionFrame({start.x_m, start.y_m, start.psi_rad}, psi_north_rad)})) {}
MissionFrame::~MissionFrame() = default;

void MissionFrame::Anchor(const std::optional<Pose2d>& truth_now, double heading_now_rad) {
  impl_->frame.Anchor(
      truth_now ? std::optional<ugv::Pose2>({truth_now->x_m, truth_now->y_m, truth_now->psi_rad})
                : std::nullopt,
      heading_now_rad);
}

MissionFrame::Pose2d MissionFrame::Truth(const Pose2d& p) const {
  const ugv::Pose2 t = impl_->frame.Truth({p.x_m, p.y_m, p.psi_rad});
  return {t.x_m, t.y_m, t.psi_rad};
}

double MissionFrame::Heading(double heading_rad) const { return impl_->frame.Heading(heading_rad); }
double MissionFrame::psi_north_rad() const { return impl_->frame.psi_north_rad(); }

}  // namespace ugv_bridge
