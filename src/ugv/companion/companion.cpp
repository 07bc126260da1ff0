#include "ugv/companion/companion.h"

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <fmt/format.h>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/firmware/fsm.h"

namespace ugv::companion {
namespace mav = ugv::mavlink;
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

std::uint64_t NowSigningTs() {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return mav::SigningTimestampFromUnixUs(static_cast<std::uint64_t>(us));
}

// A pose expressed relative to an anchor pose, placed at the mission start.
Pose2 ToMissionFrame(const Pose2& p, const Pose2& anchor, const Pose2& start) {
  const Vec2 rel = anchor.WorldToBody(p.Position() - anchor.Position());
  const Vec2 w = start.BodyToWorld(rel);
  return {start.x_m + w.x, start.y_m + w.y, WrapAngle(p.psi_rad - anchor.psi_rad + start.psi_rad)};
}

}  // namespace

// What the firmware last told us.
struct Companion::Telemetry {
  bool heartbeat = false;
  Clock::time_point heartbeat_at;
  bool armed = false;
  std::uint32_t mode = 0;
  std::uint8_t system_status = 0;
  Clock::time_point any_at;
  // Magnetometer heading.
  bool mag_seen = false;
  bool mag_calibrated = false;
  double mag_heading_rad = 0.0;
  // Truth, when published.
  bool truth_valid = false;
  Pose2 truth;
  // Last command acknowledgement.
  std::optional<mav::CommandAck> ack;
  std::string last_status;
};

// One run: the link, the EKF fed from telemetry, the mission executor.
class Companion::Session {
 public:
  Session(firmware::DatagramSocket& socket, const CompanionOptions& o)
      : socket_(socket), o_(o), link_(o.link), ekf_(MakeInitialEkfState(o.ekf, o.mission.start)) {}

  CompanionResult Run();

 private:
  bool Stopped() const { return o_.stop != nullptr && o_.stop->load(); }
  void Send(const mav::Message& m) {
    std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
    const std::size_t n = link_.Pack(m, NowSigningTs(), buf);
    socket_.Send(std::span<const std::uint8_t>(buf.data(), n));
  }
  void SendHeartbeatIfDue() {
    const auto now = Clock::now();
    if (now < next_heartbeat_) return;
    mav::Heartbeat hb;
    hb.type = mav::kMavTypeOnboardController;
    hb.autopilot = mav::kMavAutopilotInvalid;
    hb.system_status = mav::kMavStateActive;
    Send(hb);
    next_heartbeat_ = now + std::chrono::milliseconds(1000);
  }
  // Receives and handles telemetry until `deadline` (heartbeats keep going out).
  void Pump(Clock::time_point deadline);
  void Handle(const mav::FrameView& f, const mav::Message& m);
  void OnWheelDistance(const mav::WheelDistance& wd);
  void OnImu(const mav::HighresImu& imu);
  void OnMagHeading(const mav::UgvMagHeading& mh);
  void PredictTo(double fw_time_s);
  // Sends a COMMAND_LONG until acknowledged; returns the result (nullopt: no answer).
  std::optional<std::uint8_t> Command(std::uint16_t command, std::array<float, 7> params);
  bool WaitFor(const std::function<bool()>& condition, double timeout_s);
  void SendPwm(double left_us, double right_us);
  void Shutdown();
  ExecutorMeasurement Measure(double t_s) const;
  double MissionHeading(double mag_heading) const {
    return WrapAngle(mag_heading - mag_anchor_ + o_.mission.start.psi_rad);
  }

  firmware::DatagramSocket& socket_;
  const CompanionOptions& o_;
  mav::Link link_;
  Telemetry tel_;
  Clock::time_point next_heartbeat_{};
  // Navigation.
  EkfState ekf_;
  bool mission_started_ = false;
  bool have_wheels_ = false;
  std::uint64_t last_wheel_us_ = 0;
  std::array<double, 2> last_distance_m_{};
  WheelSpeeds last_wheels_;
  double last_fw_time_s_ = -1.0;
  double mag_anchor_ = 0.0;
  Pose2 truth_anchor_;
  int ekf_rejected_ = 0;
  std::vector<std::string> status_texts_;
  mav::StatustextAssembler texts_;
};

void Companion::Session::Pump(Clock::time_point deadline) {
  std::array<std::uint8_t, 2048> buf{};
  do {
    SendHeartbeatIfDue();
    const auto left = deadline - Clock::now();
    const int timeout_ms = std::max(0, static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(left).count()));
    const long n = socket_.Receive(buf, std::min(timeout_ms, 100));
    if (n > 0) {
      link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), NowSigningTs(),
                    [this](const mav::FrameView& f, const mav::Message& m) {
                      if (f.sysid == o_.target_sysid) Handle(f, m);
                    });
    }
  } while (Clock::now() < deadline && !Stopped());
}

void Companion::Session::Handle(const mav::FrameView& f, const mav::Message& m) {
  tel_.any_at = Clock::now();
  if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
    tel_.heartbeat = true;
    tel_.heartbeat_at = tel_.any_at;
    tel_.armed = (hb->base_mode & mav::kModeFlagSafetyArmed) != 0;
    tel_.mode = hb->custom_mode;
    tel_.system_status = hb->system_status;
  } else if (const auto* ack = std::get_if<mav::CommandAck>(&m)) {
    tel_.ack = *ack;
  } else if (const auto* st = std::get_if<mav::Statustext>(&m)) {
    for (auto& t : texts_.Add(f.sysid, f.compid, *st)) {
      tel_.last_status = t.text;
      status_texts_.push_back(std::move(t.text));
    }
  } else if (const auto* wd = std::get_if<mav::WheelDistance>(&m)) {
    OnWheelDistance(*wd);
  } else if (const auto* imu = std::get_if<mav::HighresImu>(&m)) {
    OnImu(*imu);
  } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
    OnMagHeading(*mh);
  } else if (const auto* t = std::get_if<mav::UgvTruth>(&m)) {
    tel_.truth_valid = true;
    tel_.truth = {t->x_m, t->y_m, t->psi_rad};
  }
}

void Companion::Session::PredictTo(double fw_time_s) {
  if (last_fw_time_s_ >= 0.0 && fw_time_s > last_fw_time_s_) EkfPredict(o_.ekf, fw_time_s - last_fw_time_s_, ekf_);
  last_fw_time_s_ = std::max(last_fw_time_s_, fw_time_s);
}

void Companion::Session::OnWheelDistance(const mav::WheelDistance& wd) {
  if (wd.count < 2) return;
  if (have_wheels_ && wd.time_usec > last_wheel_us_) {
    const double dt = static_cast<double>(wd.time_usec - last_wheel_us_) * 1e-6;
    last_wheels_ = {(wd.distance_m[0] - last_distance_m_[0]) / dt / o_.wheel_radius_m,
                    (wd.distance_m[1] - last_distance_m_[1]) / dt / o_.wheel_radius_m};
    if (mission_started_) {
      PredictTo(static_cast<double>(wd.time_usec) * 1e-6);
      const CorrectionResult r = EkfCorrect(o_.ekf, MakeWheelSpeedMeasurement(o_.ekf.sensors, last_wheels_), ekf_);
      ekf_rejected_ += r.status != CorrectionStatus::kAccepted;
    }
  }
  have_wheels_ = true;
  last_wheel_us_ = wd.time_usec;
  last_distance_m_ = {wd.distance_m[0], wd.distance_m[1]};
}

void Companion::Session::OnImu(const mav::HighresImu& imu) {
  if (!mission_started_) return;
  PredictTo(static_cast<double>(imu.time_usec) * 1e-6);
  const CorrectionResult r = EkfCorrect(o_.ekf, MakeGyroMeasurement(o_.ekf.sensors, imu.gyro_rad_s[2]), ekf_);
  ekf_rejected_ += r.status != CorrectionStatus::kAccepted;
}

void Companion::Session::OnMagHeading(const mav::UgvMagHeading& mh) {
  tel_.mag_seen = true;
  tel_.mag_calibrated = mh.calibrated != 0 && std::isfinite(mh.heading_rad);
  if (tel_.mag_calibrated) tel_.mag_heading_rad = mh.heading_rad;
  if (!mission_started_ || !tel_.mag_calibrated || !o_.use_heading) return;
  PredictTo(static_cast<double>(mh.time_usec) * 1e-6);
  const CorrectionResult r =
      EkfCorrect(o_.ekf, MakeHeadingMeasurement(o_.ekf.sensors, MissionHeading(mh.heading_rad)), ekf_);
  ekf_rejected_ += r.status != CorrectionStatus::kAccepted;
}

bool Companion::Session::WaitFor(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  while (!condition()) {
    if (Clock::now() >= deadline || Stopped()) return false;
    Pump(std::min(deadline, Clock::now() + std::chrono::milliseconds(20)));
  }
  return true;
}

std::optional<std::uint8_t> Companion::Session::Command(std::uint16_t command, std::array<float, 7> params) {
  for (int attempt = 0; attempt < o_.command_attempts && !Stopped(); ++attempt) {
    mav::CommandLong c;
    c.command = command;
    c.param = params;
    c.target_system = o_.target_sysid;
    c.target_component = mav::kCompIdAutopilot1;
    c.confirmation = static_cast<std::uint8_t>(attempt);
    tel_.ack.reset();
    Send(c);
    if (WaitFor([&] { return tel_.ack && tel_.ack->command == command; }, o_.ack_timeout_s)) return tel_.ack->result;
  }
  return std::nullopt;
}

void Companion::Session::SendPwm(double left_us, double right_us) {
  mav::SetActuatorControlTarget cmd;
  cmd.controls[0] = static_cast<float>(left_us / 20000.0);
  cmd.controls[1] = static_cast<float>(right_us / 20000.0);
  cmd.target_system = o_.target_sysid;
  cmd.target_component = mav::kCompIdAutopilot1;
  Send(cmd);
}

void Companion::Session::Shutdown() {
  SendPwm(0.0, 0.0);
  const auto safe = static_cast<float>(firmware::FsmState::kSafe);
  Command(mav::kCmdDoSetMode, {static_cast<float>(mav::kModeFlagCustomModeEnabled), safe, 0, 0, 0, 0, 0});
  Command(mav::kCmdComponentArmDisarm, {0, 0, 0, 0, 0, 0, 0});
}

ExecutorMeasurement Companion::Session::Measure(double t_s) const {
  ExecutorMeasurement m;
  m.t_s = t_s;
  m.nav = ekf_.pose();
  m.twist = ekf_.twist();
  m.truth = tel_.truth_valid ? ToMissionFrame(tel_.truth, truth_anchor_, o_.mission.start) : m.nav;
  m.wheels = last_wheels_;
  return m;
}

CompanionResult Companion::Session::Run() {
  CompanionResult res;
  auto fail = [&](const std::string& termination, const std::string& message) {
    res.termination = termination;
    res.message = message.empty() ? tel_.last_status : message;
    res.status_texts = status_texts_;
    return res;
  };

  // 1. The firmware's heartbeat and a first magnetometer report.
  if (!WaitFor([&] { return tel_.heartbeat && tel_.mag_seen; }, o_.link_wait_s))
    return fail(Stopped() ? "interrupted" : "no-link", fmt::format("no telemetry from system {} within {} s",
                                                                   o_.target_sysid, o_.link_wait_s));
  // 2. Magnetometer calibration when the firmware has none (arming requires it).
  if (!tel_.mag_calibrated && o_.calibrate) {
    const auto r = Command(mav::kCmdPreflightCalibration, {0, 1, 0, 0, 0, 0, 0});
    if (r != mav::kResultAccepted) return fail("calibration-failed", r ? "" : "no answer to the calibration command");
    if (!WaitFor([&] { return tel_.mag_calibrated && tel_.mode == static_cast<std::uint32_t>(firmware::FsmState::kSafe); },
                 o_.calibration_timeout_s))
      return fail("calibration-failed", "calibration did not finish");
    res.calibrated_here = true;
    Pump(Clock::now() + std::chrono::milliseconds(500));  // let the robot settle after the turn
  }
  // 3. Arm and switch to auto.
  const auto armed = Command(mav::kCmdComponentArmDisarm, {1, 0, 0, 0, 0, 0, 0});
  if (armed != mav::kResultAccepted) return fail("arming-refused", armed ? "" : "no answer to the arm command");
  const auto mode = Command(mav::kCmdDoSetMode, {static_cast<float>(mav::kModeFlagCustomModeEnabled),
                                                 static_cast<float>(firmware::FsmState::kRunAuto), 0, 0, 0, 0, 0});
  if (mode != mav::kResultAccepted) {
    Shutdown();
    return fail("mode-refused", mode ? "" : "no answer to the mode command");
  }

  // 4. The mission: the frame is anchored at this instant.
  mag_anchor_ = tel_.mag_heading_rad;
  truth_anchor_ = tel_.truth;
  res.truth_available = tel_.truth_valid;
  ekf_ = MakeInitialEkfState(o_.ekf, o_.mission.start);
  last_fw_time_s_ = -1.0;
  mission_started_ = true;
  res.mission_started = true;
  MissionExecutor exec(o_.mission, MakeController(o_.controller, o_.mission.controller_settings.count(o_.controller)
                                                                      ? o_.mission.controller_settings.at(o_.controller)
                                                                      : ControllerSettings{},
                                                  o_.mission.sample_time_s));
  const auto ts = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.mission.sample_time_s));
  const auto t0 = Clock::now();
  double sum_sq_err = 0.0;
  int steps = 0;
  for (int k = 0;; ++k) {
    Pump(t0 + k * ts);
    const ExecutorMeasurement m = Measure(k * o_.mission.sample_time_s);
    std::string early;
    if (Stopped()) {
      early = "interrupted";
    } else if (Seconds(Clock::now() - tel_.any_at) > o_.telemetry_timeout_s) {
      early = "link-lost";
    } else if (tel_.mode == static_cast<std::uint32_t>(firmware::FsmState::kFailsafeLink) ||
               tel_.mode == static_cast<std::uint32_t>(firmware::FsmState::kFailsafeSensor) ||
               (k > 5 && !tel_.armed)) {
      early = "firmware-failsafe";
    }
    CompanionSample sample;
    sample.truth_valid = tel_.truth_valid;
    sample.ekf = ToOdometry(ekf_);
    if (!early.empty()) {
      exec.Abort(m);
      res.termination = early;
      res.message = early == "firmware-failsafe" ? tel_.last_status : "";
      break;
    }
    const Termination t = exec.Step(m, &sample.sim);
    if (tel_.truth_valid) {
      const double e = (m.nav.Position() - m.truth.Position()).Norm();
      sum_sq_err += e * e;
      res.ekf_max_position_error_m = steps == 0 ? e : std::max(res.ekf_max_position_error_m, e);
      ++steps;
    }
    res.trace.push_back(sample);
    if (t != Termination::kRunning) {
      res.termination = TerminationName(t);
      break;
    }
    SendPwm(sample.sim.control.pwm.left_us, sample.sim.control.pwm.right_us);
  }
  res.metrics = exec.metrics();
  res.ekf_rms_position_error_m = steps > 0 ? std::sqrt(sum_sq_err / steps) : NAN;
  res.ekf_rejected = ekf_rejected_;
  if (res.termination != "link-lost") Shutdown();
  res.status_texts = status_texts_;
  return res;
}

Companion::Companion(firmware::DatagramSocket& socket, CompanionOptions options)
    : socket_(socket), options_(std::move(options)) {
  ValidateMission(options_.mission, "companion mission");
  ValidateEkfParams(options_.ekf);
  MakeController(options_.controller);  // unknown names fail here, before any I/O
}

CompanionResult Companion::Run() {
  Session session(socket_, options_);
  return session.Run();
}

void WriteCompanionTrace(const std::string& path, const CompanionResult& r) {
  std::ofstream out(path);
  if (!out) throw InputError(fmt::format("{}: cannot write file", path));
  out << "t_s,ekf_x_m,ekf_y_m,ekf_psi_rad,ekf_v_m_s,ekf_omega_rad_s,ekf_sigma_x_m,ekf_sigma_y_m,ekf_sigma_psi_rad,"
         "truth_x_m,truth_y_m,truth_psi_rad,v_ref_m_s,psi_ref_rad,v_cmd,omega_cmd,pwm_left_us,pwm_right_us,"
         "omega_left_rad_s,omega_right_rad_s,x_e_m,y_e_m,psi_e_rad,s1,s2\n";
  for (const CompanionSample& s : r.trace) {
    const SimSample& m = s.sim;
    const auto& c = m.control;
    out << fmt::format("{:.3f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},"
                       "{:.6f},{:.6f},{:.1f},{:.1f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n",
                       m.t_s, m.nav.x_m, m.nav.y_m, m.nav.psi_rad, m.v_m_s, m.omega_rad_s,
                       std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 0, 0)), std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 1, 1)),
                       std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 5, 5)), m.truth.x_m, m.truth.y_m, m.truth.psi_rad,
                       m.v_ref_m_s, m.psi_ref_rad, c.v_cmd, c.omega_cmd, c.pwm.left_us, c.pwm.right_us,
                       m.wheels.left_rad_s, m.wheels.right_rad_s, c.diag.x_e_m, c.diag.y_e_m, c.diag.psi_e_rad,
                       c.diag.s1, c.diag.s2);
  }
}

}  // namespace ugv::companion
