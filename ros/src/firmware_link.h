#pragma once
// The seam between mavlink_bridge_node (C++17, ROS) and the firmware's MAVLink
// v2 link (C++20 core: ugv/mavlink/link.h, and the firmware layer's UDP socket
// ugv::firmware::host::UdpSocket). Like core_bridge.h: plain values only, no
// MAVLink or ROS type crosses it; firmware_link.cpp is C++20.
//
// FirmwareSession owns the socket and a ugv::mavlink::Link (sysid 255, compid
// 190 by default, optional signing) and two threads:
//   receive: datagrams -> Link::Receive -> the decoded telemetry is handed to a
//            TelemetrySink (HEARTBEAT, HIGHRES_IMU, WHEEL_DISTANCE,
//            UGV_MAG_HEADING, UGV_TRUTH, STATUSTEXT) and COMMAND_ACKs to the
//            waiting Command() call;
//   tick:    HEARTBEAT at 1 Hz; while driving, a keep-alive PWM frame when
//            nothing was sent for keepalive_period_s (the firmware's link-loss
//            failsafe fires after 0.5 s without a valid frame, and a 1 Hz
//            heartbeat alone cannot hold it). The keep-alive repeats the last
//            command while it is younger than command_timeout_s, else it is PWM
//            0 (the same stale-command rule as plant_node).
// Sending is serialised by a mutex (Link::Pack is not reentrant).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace ugv_bridge {

/// Bad configuration (address, key file): one line naming what and where.
class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FirmwareLinkConfig {
  std::string udp_local =
      "127.0.0.1:14550";  ///< where telemetry arrives (the firmware's --udp-remote)
  std::string udp_remote = "127.0.0.1:14556";   ///< the firmware (its --udp-local)
  std::string signing_key_file;                 ///< empty: unsigned; else 64 hex characters
  bool require_signing = false;                 ///< drop unsigned telemetry (needs a key)
  int sysid = 255, compid = 190;                ///< this end
  int target_system = 1, target_component = 1;  ///< the firmware
  double keepalive_period_s = 0.2;
  double command_timeout_s = 0.5;
};

// Telemetry as plain values. time_us: the firmware's time since boot.
struct FwHeartbeat {
  std::uint32_t custom_mode = 0;  ///< the firmware state (2 SAFE, 3 RUN_AUTO, 5 CALIBRATING, ...)
  std::uint8_t base_mode = 0;
  bool armed = false;
};
struct FwImu {
  std::uint64_t time_us = 0;
  std::array<double, 3> gyro_rad_s{}, accel_m_s2{}, mag_ut{};
};
struct FwWheelDistance {
  std::uint64_t time_us = 0;
  double left_m = 0.0, right_m = 0.0;  ///< cumulative sprocket travel
};
struct FwMagHeading {
  std::uint64_t time_us = 0;
  double heading_rad = 0.0;  ///< NaN when uncalibrated
  bool calibrated = false;
};
struct FwTruth {
  std::uint64_t time_us = 0;
  double x_m = 0, y_m = 0, psi_rad = 0, v_m_s = 0, omega_rad_s = 0, omega_left_rad_s = 0,
         omega_right_rad_s = 0;
};

/// Called from the receive thread, in arrival order.
class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;
  virtual void OnHeartbeat(const FwHeartbeat&) {}
  virtual void OnImu(const FwImu&) {}
  virtual void OnWheelDistance(const FwWheelDistance&) {}
  virtual void OnMagHeading(const FwMagHeading&) {}
  virtual void OnTruth(const FwTruth&) {}
  virtual void OnStatusText(int /*severity*/, const std::string& /*text*/) {}
};

/// The firmware's state numbers (HEARTBEAT custom_mode, docs/firmware.md).
enum FwState : std::uint32_t { kFwSafe = 2, kFwRunAuto = 3, kFwCalibrating = 5 };
/// COMMAND_ACK results.
enum FwResult : int { kFwNoAck = -1, kFwAccepted = 0, kFwDenied = 2 };
/// Human-readable state / result names.
std::string FwStateName(std::uint32_t custom_mode);
std::string FwResultName(int result);

struct LinkCounters {
  std::uint64_t accepted = 0, bad_checksum = 0, dropped_unsigned = 0, dropped_bad_signature = 0,
                sent = 0;
};

class FirmwareSession {
 public:
  /// Opens the socket and starts the threads; throws LinkError on bad configuration.
  FirmwareSession(const FirmwareLinkConfig& config, TelemetrySink* sink);
  ~FirmwareSession();  ///< stops the threads

  /// The latest firmware heartbeat, waiting up to timeout_s for the first one.
  std::optional<FwHeartbeat> WaitForHeartbeat(double timeout_s);
  std::optional<FwHeartbeat> last_heartbeat() const;
  /// The latest UGV_MAG_HEADING's calibrated flag, waiting up to timeout_s for one.
  std::optional<bool> WaitForMagStatus(double timeout_s);
  /// Waits until the magnetometer reports calibrated; false on timeout.
  bool WaitForCalibrated(double timeout_s);

  /// COMMAND_LONG to the firmware; waits for its ACK (attempts x ack_timeout_s).
  /// Returns the MAV_RESULT or kFwNoAck.
  int Command(std::uint16_t command, const std::array<float, 7>& params, double ack_timeout_s = 1.0,
              int attempts = 3);
  int Arm(bool arm, double ack_timeout_s = 1.0, int attempts = 3);
  /// 176 with base_mode CUSTOM_MODE_ENABLED and custom_mode = state (2 safe, 3 auto).
  int SetMode(std::uint32_t custom_mode, double ack_timeout_s = 1.0, int attempts = 3);
  int CalibrateMagnetometer();  ///< 241 with param2 = 1

  /// SET_ACTUATOR_CONTROL_TARGET now (controls = PWM / 20000); also the keep-alive's command.
  void SendPwm(double pwm_left_us, double pwm_right_us);
  /// Turns the keep-alive PWM on (after auto mode) or off.
  void SetDriving(bool driving);

  LinkCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Wheel speeds from the cumulative distances of WHEEL_DISTANCE:
/// omega = (d_k - d_j) / (t_k - t_j) / r over at least period_s (the encoder
/// counts quantise a shorter window too coarsely: one count is 0.44 mm).
class WheelSpeedEstimator {
 public:
  WheelSpeedEstimator(double wheel_radius_m, double period_s);
  struct Speeds {
    double left_rad_s = 0.0, right_rad_s = 0.0, dt_s = 0.0;
  };
  /// Returns the speeds when period_s has passed since the last output.
  std::optional<Speeds> Update(std::uint64_t time_us, double left_m, double right_m);
  void Reset();

 private:
  double r_m_, period_s_;
  bool have_ = false;
  std::uint64_t t0_us_ = 0;
  double left0_m_ = 0.0, right0_m_ = 0.0;
};

/// The mission frame of a firmware run: the world frame is the pose the robot
/// has when the mission starts (after the calibration turn), placed at `start`.
/// Anchor() records the twin's truth pose and the magnetometer heading at that
/// moment; then
///   truth in the mission frame  T_m = start (+) anchor^-1 (+) T_twin   (SE(2) composition)
///   heading in the mission frame psi = heading - heading_anchor + start.psi
/// (or psi = heading + psi_north when psi_north is given: docs/conventions.md, docs/firmware.md).
class MissionFrame {
 public:
  struct Pose2d {
    double x_m = 0.0, y_m = 0.0, psi_rad = 0.0;
  };
  explicit MissionFrame(const Pose2d& start, std::optional<double> psi_north_rad = std::nullopt);
  void Anchor(const std::optional<Pose2d>& truth_now, double heading_now_rad);
  Pose2d Truth(const Pose2d& twin) const;
  double Heading(double heading_rad) const;
  double psi_north_rad() const { return psi_north_rad_; }

 private:
  Pose2d start_, anchor_;
  bool have_truth_anchor_ = false;
  double psi_north_rad_ = 0.0;
  bool fixed_north_ = false;
};

}  // namespace ugv_bridge
