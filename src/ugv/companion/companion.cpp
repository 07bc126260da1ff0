#include "ugv/companion/companion.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "ugv/client/firmware_client.h"
#include "ugv/client/mission_frame.h"
#include "ugv/client/wheel_speed.h"
#include "ugv/core/angles.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/sim/mission_navigation.h"
#include "ugv/sim/stop_reason.h"

namespace ugv::companion {
namespace mav = ugv::mavlink;
namespace {

using Clock = std::chrono::steady_clock;
using mav::SystemMode;

client::FirmwareClientConfig ClientConfig(const CompanionOptions& o) {
  client::FirmwareClientConfig c;
  c.link = o.link;
  c.target_system = o.target_sysid;
  c.heartbeat_type = mav::kMavTypeOnboardController;
  c.ack_timeout_s = o.ack_timeout_s;
  c.command_attempts = o.command_attempts;
  c.wheel_radius_m = o.wheel_radius_m;
  c.stop = o.stop;
  return c;
}

}  // namespace

void ApplyNavigationRequest(Mission& m, const std::string& planner, const std::string& map) {
  if (!planner.empty()) {
    const std::vector<std::string> names = PlannerNames();
    if (std::find(names.begin(), names.end(), planner) == names.end())
      throw InputError(fmt::format("--planner '{}': not one of grid, none", planner));
    m.navigation.planner = planner;
  }
  if (!map.empty()) {
    if (!std::filesystem::exists(map)) throw InputError(fmt::format("--map {}: no such file", map));
    try {
      m.map = LoadMapLayer(map);
    } catch (const InputError& e) {
      throw InputError(fmt::format("--map: {}", e.what()));
    }
    m.navigation.map = map;
    ValidateMission(m, fmt::format("--map {}: mission {}", map, m.name));
  }
  PrepareNavigation(m);
}

// One run: the firmware client, the EKF fed from its telemetry, the mission executor.
class Companion::Session {
 public:
  Session(io::DatagramSocket& socket, const CompanionOptions& o)
      : o_(o),
        ekf_(MakeInitialEkfState(o.ekf, o.mission.start)),
        frame_(o.mission.start),
        // Every WHEEL_DISTANCE sample: the EKF weighs each by its variance.
        wheels_(o.wheel_radius_m, 0.0),
        client_(
            socket, ClientConfig(o),
            [this](const mav::FrameView&, const mav::Message& m) { OnMessage(m); },
            [this](std::uint8_t, const std::string& text) {
              std::lock_guard lock(nav_mutex_);
              status_texts_.push_back(text);
            }) {}

  CompanionResult Run();

 private:
  bool Stopped() const { return client_.stop_requested(); }
  client::StartResult StartFirmware();
  // Receive thread: telemetry into the EKF (once the mission runs).
  void OnMessage(const mav::Message& m);
  void PredictTo(double fw_time_s);
  void Count(const CorrectionResult& r) {
    ekf_rejected_ += r.status != CorrectionStatus::kAccepted;
  }
  ExecutorMeasurement Measure(double t_s, const client::Telemetry& tel);
  std::vector<std::string> StatusTexts() {
    std::lock_guard lock(nav_mutex_);
    return status_texts_;
  }

  const CompanionOptions& o_;
  // Navigation, guarded by nav_mutex_ (the receive thread writes, the loop reads).
  std::mutex nav_mutex_;
  EkfState ekf_;
  client::MissionFrame frame_;
  client::WheelSpeedEstimator wheels_;
  bool mission_started_ = false;
  WheelSpeeds last_wheels_;
  double last_fw_time_s_ = -1.0;
  int ekf_rejected_ = 0;
  std::vector<std::string> status_texts_;
  // Last: its threads call into the members above until it is destroyed.
  client::FirmwareClient client_;
};

void Companion::Session::PredictTo(double fw_time_s) {
  if (last_fw_time_s_ >= 0.0 && fw_time_s > last_fw_time_s_)
    EkfPredict(o_.ekf, fw_time_s - last_fw_time_s_, ekf_);
  last_fw_time_s_ = std::max(last_fw_time_s_, fw_time_s);
}

void Companion::Session::OnMessage(const mav::Message& m) {
  std::lock_guard lock(nav_mutex_);
  if (const auto* wd = std::get_if<mav::WheelDistance>(&m)) {
    if (wd->count < 2) return;
    const auto w = wheels_.Update(wd->time_usec, wd->distance_m[0], wd->distance_m[1]);
    if (!w) return;
    last_wheels_ = {w->left_rad_s, w->right_rad_s};
    if (!mission_started_) return;
    PredictTo(static_cast<double>(wd->time_usec) * 1e-6);
    Count(EkfCorrect(o_.ekf, MakeWheelSpeedMeasurement(o_.ekf.sensors, last_wheels_), ekf_));
  } else if (const auto* imu = std::get_if<mav::HighresImu>(&m)) {
    if (!mission_started_) return;
    PredictTo(static_cast<double>(imu->time_usec) * 1e-6);
    Count(EkfCorrect(o_.ekf, MakeGyroMeasurement(o_.ekf.sensors, imu->gyro_rad_s[2]), ekf_));
  } else if (const auto* mh = std::get_if<mav::UgvMagHeading>(&m)) {
    const bool calibrated = mh->calibrated != 0 && std::isfinite(mh->heading_rad);
    if (!mission_started_ || !calibrated || !o_.use_heading) return;
    PredictTo(static_cast<double>(mh->time_usec) * 1e-6);
    Count(EkfCorrect(
        o_.ekf, MakeHeadingMeasurement(o_.ekf.sensors, frame_.Heading(mh->heading_rad)), ekf_));
  }
}

ExecutorMeasurement Companion::Session::Measure(double t_s, const client::Telemetry& tel) {
  std::lock_guard lock(nav_mutex_);
  ExecutorMeasurement m;
  m.t_s = t_s;
  m.nav = ekf_.pose();
  m.twist = ekf_.twist();
  m.truth = tel.truth ? frame_.Truth(tel.truth->pose) : m.nav;
  m.wheels = last_wheels_;
  return m;
}

client::StartResult Companion::Session::StartFirmware() {
  client::StartOptions start;
  start.mode = SystemMode::kRunAuto;
  start.link_wait_s = o_.link_wait_s;
  start.calibrate = o_.calibrate;
  start.calibration_timeout_s = o_.calibration_timeout_s;
  // Zero PWM with the keep-alive from the arming on: once the mode is SYS_RUN_AUTO the
  // firmware needs a valid frame every link timeout (0.5 s), and between the mode's
  // ACK and the mission's first command only the 1 Hz HEARTBEAT would come.
  start.on_armed = [this] {
    client_.SendPwm(0.0, 0.0);
    client_.SetKeepAlive(true);
  };
  return client_.Start(start);
}

CompanionResult Companion::Session::Run() {
  CompanionResult res;
  auto finish = [&](const std::string& termination, const std::string& message) {
    res.termination = termination;
    res.message = message.empty() ? client_.telemetry().statustext : message;
    res.status_texts = StatusTexts();
    return res;
  };

  // 1. Heartbeat, calibration when needed, arm, auto mode.
  const client::StartResult started = StartFirmware();
  res.calibrated_here = started.calibrated_here;
  if (!started.ok()) {
    if (started.armed) client_.Stop();  // never leave it armed behind a refused mode
    return finish(started.failure, started.message);
  }

  // 2. The mission: the frame is anchored at this instant.
  const client::Telemetry at_start = client_.telemetry();
  {
    std::lock_guard lock(nav_mutex_);
    frame_.Anchor(at_start.truth ? std::optional<Pose2>(at_start.truth->pose) : std::nullopt,
                  at_start.mag_heading_rad);
    ekf_ = MakeInitialEkfState(o_.ekf, o_.mission.start);
    last_fw_time_s_ = -1.0;
    mission_started_ = true;
  }
  res.truth_available = at_start.truth.has_value();
  res.mission_started = true;
  MissionExecutor exec(o_.mission, MakeController(o_.controller));
  if (exec.navigator() != nullptr && exec.navigator()->plan().found())
    res.planned_path = exec.navigator()->plan().path;
  // The step in wall time: Ts of the firmware's clock, which runs time_scale times faster.
  const auto ts = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(o_.mission.sample_time_s / o_.time_scale));
  const auto t0 = Clock::now();
  double sum_sq_err = 0.0;
  int steps = 0;
  for (int k = 0;; ++k) {
    // Sleep to the step (telemetry arrives meanwhile); wake early on a stop request.
    client_.WaitFor([&](const client::Telemetry&) { return Clock::now() >= t0 + k * ts; },
                    std::chrono::duration<double>(t0 + k * ts - Clock::now()).count());
    const client::Telemetry tel = client_.telemetry();
    const ExecutorMeasurement m = Measure(k * o_.mission.sample_time_s, tel);
    std::string early;
    if (Stopped()) {
      early = "interrupted";
    } else if (tel.SecondsSinceMessage() > o_.telemetry_timeout_s) {
      early = "link-lost";
    } else if (tel.InMode(SystemMode::kFailsafeLink) || tel.InMode(SystemMode::kFailsafeSensor) ||
               (k > 5 && !tel.armed)) {
      early = "firmware-failsafe";
    }
    CompanionSample sample;
    sample.truth_valid = tel.truth.has_value();
    {
      std::lock_guard lock(nav_mutex_);
      sample.ekf = ToOdometry(ekf_);
    }
    if (!early.empty()) {
      exec.Abort(m);
      res.termination = early;
      res.message = early == "firmware-failsafe" ? tel.statustext : "";
      break;
    }
    const Termination t = exec.Step(m, &sample.sim);
    if (tel.truth) {
      const double e = (m.nav.Position() - m.truth.Position()).Norm();
      sum_sq_err += e * e;
      res.ekf_max_position_error_m = steps == 0 ? e : std::max(res.ekf_max_position_error_m, e);
      ++steps;
    }
    res.trace.push_back(sample);
    if (t != Termination::kRunning) {
      res.termination = TerminationName(t);
      if (t == Termination::kStuck) res.message = StopReasonText(exec.metrics().stop);
      break;
    }
    client_.SendPwm(sample.sim.control.pwm.left_us, sample.sim.control.pwm.right_us);
  }
  res.metrics = exec.metrics();
  if (exec.navigator() != nullptr && exec.navigator()->plan().found())
    res.last_path = exec.navigator()->plan().path;
  res.ekf_rms_position_error_m = steps > 0 ? std::sqrt(sum_sq_err / steps) : NAN;
  {
    std::lock_guard lock(nav_mutex_);
    res.ekf_rejected = ekf_rejected_;
  }
  if (res.termination != "link-lost") client_.Stop();
  res.status_texts = StatusTexts();
  return res;
}

Companion::Companion(io::DatagramSocket& socket, CompanionOptions options)
    : socket_(socket), options_(std::move(options)) {
  if (!(options_.time_scale >= 1.0 && options_.time_scale <= 64.0))
    throw InputError(
        fmt::format("--time-scale {} must be in [1, 64] (the firmware's)", options_.time_scale));
  ValidateMission(options_.mission, "companion mission");
  ApplyNavigationRequest(options_.mission, options_.planner, options_.map);
  ValidateEkfParams(options_.ekf);  // the controller comes resolved and checked
}

CompanionResult Companion::Run() {
  Session session(socket_, options_);
  return session.Run();
}

void WriteCompanionTrace(const std::string& path, const CompanionResult& r) {
  std::string out;  // written whole (WriteFileAtomically): never a half trace
  out +=
      "t_s,ekf_x_m,ekf_y_m,ekf_psi_rad,ekf_v_m_s,ekf_omega_rad_s,ekf_sigma_x_m,ekf_sigma_y_m,"
      "ekf_sigma_psi_rad,"
      "truth_x_m,truth_y_m,truth_psi_rad,v_ref_m_s,psi_ref_rad,v_cmd,omega_cmd,pwm_left_us,pwm_"
      "right_us,"
      "omega_left_rad_s,omega_right_rad_s,x_e_m,y_e_m,psi_e_rad,s1,s2";
  const bool planner = r.metrics.planner;
  out += planner ? ",recovery,carrot_x_m,carrot_y_m\n" : "\n";
  for (const CompanionSample& s : r.trace) {
    const SimSample& m = s.sim;
    const auto& c = m.control;
    out += fmt::format(
        "{:.3f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}"
        ",{:.6f},"
        "{:.6f},{:.6f},{:.1f},{:.1f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}",
        m.t_s, m.nav.x_m, m.nav.y_m, m.nav.psi_rad, m.v_m_s, m.omega_rad_s,
        std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 0, 0)),
        std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 1, 1)),
        std::sqrt(s.ekf.Cov(s.ekf.pose_covariance, 5, 5)), m.truth.x_m, m.truth.y_m,
        m.truth.psi_rad, m.v_ref_m_s, m.psi_ref_rad, c.v_cmd, c.omega_cmd, c.pwm.left_us,
        c.pwm.right_us, m.wheels.left_rad_s, m.wheels.right_rad_s, c.diag.x_e_m, c.diag.y_e_m,
        c.diag.psi_e_rad, c.diag.s1, c.diag.s2);
    out +=
        planner ? fmt::format(",{},{:.6f},{:.6f}\n", m.recovery, m.carrot_m.x, m.carrot_m.y) : "\n";
  }
  WriteFileAtomically(path, out);
}

void WritePathCsv(const std::string& path, const std::vector<Vec2>& points) {
  std::vector<double> x, y;
  for (const Vec2& p : points) {
    x.push_back(p.x);
    y.push_back(p.y);
  }
  WriteCsv(path, {"x_m", "y_m"}, {x, y});
}

}  // namespace ugv::companion
