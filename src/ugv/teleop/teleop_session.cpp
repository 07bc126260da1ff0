#include "ugv/teleop/teleop_session.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ugv::teleop {
namespace mav = ugv::mavlink;
namespace {

client::FirmwareClientConfig ClientConfig(const mav::LinkConfig& link,
                                          const std::atomic<bool>* stop) {
  client::FirmwareClientConfig c;
  c.link = link;
  c.target_system = 1;
  c.target_component = mav::kCompIdAutopilot1;
  c.heartbeat_type = mav::kMavTypeGcs;
  // MANUAL_CONTROL at 10 Hz, held: a terminal sends no key-up, the stick stays put.
  c.keepalive_period_s = 0.1;
  c.stop = stop;
  return c;
}

}  // namespace

double DriveMeasurement::forward_m() const {
  if (!truth) return 0.0;
  return (last.x_m - start.x_m) * std::cos(start.psi_rad) +
         (last.y_m - start.y_m) * std::sin(start.psi_rad);
}

TeleopSession::TeleopSession(io::DatagramSocket& socket, const mav::LinkConfig& link,
                             const std::atomic<bool>* stop)
    : client_(socket, ClientConfig(link, stop),
              [this](const mav::FrameView&, const mav::Message& m) {
                if (const auto* t = std::get_if<mav::UgvTruth>(&m)) OnTruth(*t);
              }) {}

void TeleopSession::OnTruth(const mav::UgvTruth& t) {
  std::lock_guard lock(mutex_);
  if (!measuring_) return;
  const Pose2 p{t.x_m, t.y_m, t.psi_rad};
  if (!m_.truth) {
    m_.truth = true;
    m_.start = p;
  } else {
    m_.path_m += std::hypot(p.x_m - m_.last.x_m, p.y_m - m_.last.y_m);
  }
  m_.last = p;
  m_.max_speed_m_s = std::max(m_.max_speed_m_s, std::abs(static_cast<double>(t.v_m_s)));
  m_.final_speed_m_s = t.v_m_s;
}

void TeleopSession::Start(double connect_timeout_s, const std::string& no_link,
                          const std::function<void(const std::string&)>& progress) {
  client::StartOptions o;
  o.mode = mav::SystemMode::kRunManual;
  o.link_wait_s = connect_timeout_s;
  o.calibration_timeout_s = 60.0;  // the firmware's own limit is shorter
  o.progress = progress;
  // Zero-stick MANUAL_CONTROL from now on: once in SYS_RUN_MANUAL the firmware needs
  // a valid message every link timeout (0.5 s), and HEARTBEAT is only 1 Hz.
  o.on_armed = [this] {
    armed_by_us_ = true;
    client_.SendManualControl(0, 0);
    client_.SetKeepAlive(true);
  };
  const client::StartResult r = client_.Start(o);
  calibrated_now_ = r.calibrated_here;
  if (r.ok()) return;
  if (r.armed) Stop();  // never leave the robot armed behind a failed start
  if (r.failure == "interrupted")
    throw std::runtime_error("interrupted while starting the session");
  if (r.failure == "no-link" && !client_.telemetry().heartbeat) throw std::runtime_error(no_link);
  throw std::runtime_error(r.message);
}

void TeleopSession::Connect(double connect_timeout_s, const std::string& no_link) {
  if (!client_.WaitFor([](const client::Telemetry& t) { return t.heartbeat; }, connect_timeout_s)) {
    if (client_.stop_requested())
      throw std::runtime_error("interrupted while waiting for the firmware");
    throw std::runtime_error(no_link);
  }
}

bool TeleopSession::SelectMode(mav::SystemMode mode) {
  const client::CommandResult r = client_.SetMode(mode);
  if (!r.accepted())
    fmt::print(stderr, "ugv teleop: selecting {} failed: {}\n", mav::SystemModeName(mode),
               r.reason);
  return r.accepted();
}

void TeleopSession::SetStick(Stick s) {
  client_.SendManualControl(static_cast<std::int16_t>(s.throttle),
                            static_cast<std::int16_t>(s.steer));
}

void TeleopSession::BeginMeasuring() {
  std::lock_guard lock(mutex_);
  measuring_ = true;
}

DriveMeasurement TeleopSession::measurement() const {
  std::lock_guard lock(mutex_);
  return m_;
}

bool TeleopSession::Stop() {
  const client::StopResult r = client_.Stop();
  {
    std::lock_guard lock(mutex_);
    measuring_ = false;
  }
  if (!r.safe.accepted() && !(r.safe.result && r.in_failure))
    fmt::print(stderr, "ugv teleop: selecting SYS_SAFE failed: {}\n", r.safe.reason);
  if (!r.disarm.accepted())
    fmt::print(stderr, "ugv teleop: disarming failed: {}\n", r.disarm.reason);
  return r.ok;
}

void TeleopTarget::Engage() {
  session_.Start(connect_timeout_s_, no_link_, progress_);
  session_.BeginMeasuring();  // again after a re-arm: the drive is measured while armed
}

bool TeleopTarget::SelectAuto(bool autonomous) {
  return session_.SelectMode(autonomous ? mavlink::SystemMode::kRunAuto
                                        : mavlink::SystemMode::kRunManual);
}

}  // namespace ugv::teleop
