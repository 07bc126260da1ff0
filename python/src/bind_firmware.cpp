// A client of a running `ugv-firmware` (or the robot) over MAVLink/UDP: the
// library's FirmwareClient, as `ugv record --firmware` and `ugv teleop` use it.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <memory>

#include "common.h"
#include "ugv/client/firmware_client.h"
#include "ugv/core/error.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"

namespace ugv::python {
namespace {

namespace mav = ugv::mavlink;

mav::SystemMode ModeNamed(const std::string& name) {
  if (name == "auto") return mav::SystemMode::kRunAuto;
  if (name == "manual") return mav::SystemMode::kRunManual;
  throw InputError(fmt::format("mode: '{}' is not one of auto, manual", name));
}

class PyFirmwareClient {
 public:
  PyFirmwareClient(const std::string& local, const std::string& remote,
                   const std::string& signing_key, double command_timeout_s) {
    mav::LinkConfig link;
    link.sysid = 255;   // a ground station
    link.compid = 190;  // MAV_COMP_ID_MISSIONPLANNER
    if (!signing_key.empty()) link.key = io::ReadSigningKeyFile(signing_key, "signing_key");
    socket_ = std::make_unique<io::UdpSocket>(io::ParseSocketAddress(local, "local"),
                                              io::ParseSocketAddress(remote, "remote"), "local");
    client::FirmwareClientConfig c;
    c.link = link;
    c.heartbeat_type = mav::kMavTypeGcs;
    c.command_timeout_s = command_timeout_s;
    c.stop = &stop_;
    client_ = std::make_unique<client::FirmwareClient>(*socket_, c);
  }

  // The start sequence: link, magnetometer calibration if needed, arm, mode.
  py::dict Start(const std::string& mode, bool calibrate, double link_wait_s) {
    client::StartOptions o;
    o.mode = ModeNamed(mode);
    o.calibrate = calibrate;
    o.link_wait_s = link_wait_s;
    o.on_armed = [this] {
      client_->SendPwm(0.0, 0.0);
      client_->SetKeepAlive(true);
    };
    stop_ = false;
    const client::StartResult r = RunInterruptible([&] { return client_->Start(o); }, stop_);
    if (!r.ok()) {
      if (r.armed) client_->Stop();
      throw std::runtime_error(r.failure + ": " + r.message);
    }
    return py::dict(py::arg("calibrated_here") = r.calibrated_here,
                    py::arg("calibration") = r.calibration_message);
  }

  py::dict Stop() {
    stop_ = false;
    const client::StopResult r = RunInterruptible([&] { return client_->Stop(); }, stop_);
    client_->SetKeepAlive(false);
    return py::dict(py::arg("ok") = r.ok, py::arg("armed_after") = r.armed_after,
                    py::arg("safe") = r.safe.reason, py::arg("disarm") = r.disarm.reason);
  }

  bool Arm(bool arm) {
    stop_ = false;
    const client::CommandResult r = RunInterruptible([&] { return client_->Arm(arm); }, stop_);
    if (!r.accepted()) throw std::runtime_error((arm ? "arm: " : "disarm: ") + r.reason);
    return true;
  }

  bool WaitForLink(double timeout_s) {
    stop_ = false;
    return RunInterruptible(
        [&] {
          return client_->WaitFor([](const client::Telemetry& t) { return t.heartbeat; },
                                  timeout_s);
        },
        stop_);
  }

  void SendPwm(double left_us, double right_us) {
    if (!std::isfinite(left_us) || !std::isfinite(right_us) || std::abs(left_us) > 20000.0 ||
        std::abs(right_us) > 20000.0)
      throw InputError(fmt::format("send_pwm: {}, {} us: each must be finite, |PWM| <= 20000",
                                   left_us, right_us));
    client_->SendPwm(left_us, right_us);
  }

  void SetKeepAlive(bool on) { client_->SetKeepAlive(on); }
  bool telemetry_armed() const { return client_->telemetry().armed; }
  py::dict Telemetry() const;

 private:
  std::atomic<bool> stop_{false};
  std::unique_ptr<io::UdpSocket> socket_;
  std::unique_ptr<client::FirmwareClient> client_;
};

py::dict PyFirmwareClient::Telemetry() const {
  const client::Telemetry t = client_->telemetry();
  py::dict d;
  d["heartbeat"] = t.heartbeat;
  d["heartbeats"] = t.heartbeats;
  d["armed"] = t.armed;
  d["mode"] = t.ModeName();
  d["system_status"] = t.system_status;
  d["seconds_since_message"] = t.SecondsSinceMessage();
  d["mag_calibrated"] = t.mag_calibrated ? py::object(py::bool_(*t.mag_calibrated)) : py::none();
  d["mag_heading_rad"] = t.mag_heading_rad;
  d["wheels_rad_s"] = t.wheels
                          ? py::object(py::make_tuple(t.wheels->left_rad_s, t.wheels->right_rad_s))
                          : py::object(py::none());
  if (t.truth)
    d["truth"] =
        py::dict(py::arg("time_us") = t.truth->time_us, py::arg("x_m") = t.truth->pose.x_m,
                 py::arg("y_m") = t.truth->pose.y_m, py::arg("psi_rad") = t.truth->pose.psi_rad,
                 py::arg("v_m_s") = t.truth->v_m_s, py::arg("omega_rad_s") = t.truth->omega_rad_s,
                 py::arg("omega_left_rad_s") = t.truth->omega_left_rad_s,
                 py::arg("omega_right_rad_s") = t.truth->omega_right_rad_s);
  else
    d["truth"] = py::none();
  d["statustext"] = t.statustext;
  d["failure"] = t.failure_seen ? py::object(py::str(t.failure_text)) : py::object(py::none());
  return d;
}

}  // namespace

void BindFirmware(py::module_& m) {
  py::class_<PyFirmwareClient>(m, "FirmwareClient",
                               "A MAVLink client of a running ugv-firmware (docs/firmware.md).")
      .def(py::init<const std::string&, const std::string&, const std::string&, double>(),
           py::arg("local") = "127.0.0.1:14550", py::arg("remote") = "127.0.0.1:14556",
           py::arg("signing_key") = "", py::arg("command_timeout_s") = 0.5,
           "Binds `local` (the firmware's --udp-remote) and talks to `remote` (its --udp-local). "
           "A drive command older than command_timeout_s is repeated as zero (inf: held).")
      .def("wait_for_link", &PyFirmwareClient::WaitForLink, py::arg("timeout_s") = 10.0,
           "True once a HEARTBEAT arrived, False after timeout_s.")
      .def("start", &PyFirmwareClient::Start, py::arg("mode") = "auto", py::arg("calibrate") = true,
           py::arg("link_wait_s") = 10.0,
           "Link, magnetometer calibration when needed, arm, then mode 'auto' (PWM commands) or "
           "'manual'; raises RuntimeError with the firmware's reason.")
      .def("arm", &PyFirmwareClient::Arm, py::arg("arm") = true,
           "Arms (or disarms); raises RuntimeError when the firmware refuses.")
      .def("send_pwm", &PyFirmwareClient::SendPwm, py::arg("pwm_left_us"), py::arg("pwm_right_us"),
           "SET_ACTUATOR_CONTROL_TARGET now, repeated by the keep-alive.")
      .def("keep_alive", &PyFirmwareClient::SetKeepAlive, py::arg("on"))
      .def("telemetry", &PyFirmwareClient::Telemetry,
           "What the firmware last said: mode, armed, wheel speeds, twin truth (SITL).")
      .def("stop", &PyFirmwareClient::Stop, "Zero PWM, SYS_SAFE, disarm.")
      .def("__enter__", [](py::object self) { return self; })
      .def(
          "__exit__",
          [](PyFirmwareClient& c, const py::args&) {
            if (c.telemetry_armed()) c.Stop();
          },
          "Stops (zero PWM, SYS_SAFE, disarm) when the firmware is armed.");
}

}  // namespace ugv::python
