// C++20 side of joy_link.h: the teleop layer behind plain values. No ROS header here.
#include "joy_link.h"

#include <chrono>
#include <mutex>

#include "ugv/core/error.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"
#include "ugv/teleop/gamepad_driver.h"
#include "ugv/teleop/teleop_session.h"

namespace ugv_bridge {
namespace tp = ugv::teleop;
using Clock = std::chrono::steady_clock;

namespace {

ugv::mavlink::LinkConfig LinkConfigOf(const JoyTeleopConfig& c) {
  ugv::mavlink::LinkConfig l;
  l.sysid = 255;   // a ground station
  l.compid = 190;  // MAV_COMP_ID_MISSIONPLANNER
  if (!c.signing_key_file.empty())
    l.key = ugv::io::ReadSigningKeyFile(c.signing_key_file, "signing_key_file");
  return l;
}

tp::GamepadMap MapOf(const JoyTeleopConfig& c) {
  return tp::LoadGamepadMap(c.mapping_file.empty() ? tp::BundledGamepadMapDir() + "/joy_xbox.yaml"
                                                   : c.mapping_file);
}

}  // namespace

struct JoyTeleop::Impl {
  Impl(const JoyTeleopConfig& c, std::function<void(const std::string&)> n)
      : config(c),
        note(std::move(n)),
        joy(MapOf(c)),
        socket(ugv::io::ParseSocketAddress(c.udp_local, "udp_local"),
               ugv::io::ParseSocketAddress(c.udp_remote, "udp_remote"), "udp_local"),
        session(socket, LinkConfigOf(c), c.stop),
        target(session, c.connect_timeout_s, NoLink(c), note),
        driver(target, note) {
    if (!(c.joy_timeout_s > 0.0))
      throw LinkError("joy_timeout = " + std::to_string(c.joy_timeout_s) + " s must be > 0");
  }
  static std::string NoLink(const JoyTeleopConfig& c) {
    return "no HEARTBEAT from the firmware within " + std::to_string(c.connect_timeout_s) +
           " s: is ugv-firmware sending to " + c.udp_local + " and listening on " + c.udp_remote +
           "?";
  }

  JoyTeleopConfig config;
  std::function<void(const std::string&)> note;
  mutable std::mutex mu;  // joy, frame, last_joy (subscriber thread vs. Step)
  tp::JoyFrames joy;
  tp::PadFrame frame;  ///< the newest stick and the presses since the last Step
  std::optional<Clock::time_point> last_joy;
  ugv::io::UdpSocket socket;
  tp::TeleopSession session;
  tp::TeleopTarget target;
  tp::GamepadDriver driver;
};

JoyTeleop::JoyTeleop(const JoyTeleopConfig& c, std::function<void(const std::string&)> note) {
  try {
    impl_ = std::make_unique<Impl>(c, std::move(note));
  } catch (const ugv::InputError& e) {
    throw LinkError(e.what());
  }
}

JoyTeleop::~JoyTeleop() = default;

void JoyTeleop::Connect() {
  try {
    impl_->session.Connect(impl_->config.connect_timeout_s, Impl::NoLink(impl_->config));
  } catch (const std::runtime_error& e) {
    throw LinkError(e.what());
  }
}

void JoyTeleop::OnJoy(const std::vector<float>& axes, const std::vector<int>& buttons) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  tp::PadFrame f = impl_->joy.Update(axes, buttons);
  impl_->frame.present = true;
  impl_->frame.stick = f.stick;
  impl_->frame.presses.insert(impl_->frame.presses.end(), f.presses.begin(), f.presses.end());
  impl_->last_joy = Clock::now();
}

void JoyTeleop::Step() {
  tp::PadFrame f;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    const bool fresh =
        impl_->last_joy && std::chrono::duration<double>(Clock::now() - *impl_->last_joy).count() <=
                               impl_->config.joy_timeout_s;
    if (fresh) f = impl_->frame;
    impl_->frame.presses.clear();
    if (!fresh) impl_->frame = {};  // nothing from before the silence is kept
  }
  impl_->driver.Update(f);
}

bool JoyTeleop::Finish() { return impl_->driver.Finish(); }

bool JoyTeleop::quit() const { return impl_->driver.state() == tp::DriveState::kQuit; }

std::string JoyTeleop::state() const { return tp::ToString(impl_->driver.state()); }

FwHeartbeat JoyTeleop::heartbeat() const {
  const ugv::client::Telemetry t = impl_->session.telemetry();
  FwHeartbeat h;
  h.custom_mode = t.mode;
  h.armed = t.armed;
  return h;
}

std::optional<FwTruth> JoyTeleop::truth() const {
  const ugv::client::Telemetry t = impl_->session.telemetry();
  if (!t.truth) return std::nullopt;
  return FwTruth{t.truth->time_us,
                 t.truth->pose.x_m,
                 t.truth->pose.y_m,
                 t.truth->pose.psi_rad,
                 t.truth->v_m_s,
                 t.truth->omega_rad_s,
                 t.truth->omega_left_rad_s,
                 t.truth->omega_right_rad_s};
}

}  // namespace ugv_bridge
