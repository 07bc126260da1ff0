#pragma once
// The seam between mavlink_bridge_node (C++17, ROS) and the firmware client
// (C++20 core: ugv/client/firmware_client.h, the same session the companion and
// `ugv teleop` run). Like core_bridge.h: plain values only, no MAVLink or ROS type
// crosses it; firmware_link.cpp is C++20.
//
// FirmwareSession owns the UDP socket and a ugv::client::FirmwareClient (sysid
// 255, compid 190 by default, optional signing): its receive thread hands the
// decoded telemetry to a TelemetrySink (HEARTBEAT, HIGHRES_IMU, WHEEL_DISTANCE,
// UGV_MAG_HEADING, UGV_TRUTH, STATUSTEXT); its tick thread sends HEARTBEAT at
// 1 Hz and, while driving, the keep-alive PWM frame (the last command while it is
// younger than command_timeout_s, else PWM 0: the same stale-command rule as
// plant_node). Start and Stop are the client's sequences.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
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
  const std::atomic<bool>* stop = nullptr;  ///< ends the start sequence's waits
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

struct FwStartOptions {
  double connect_timeout_s = 30.0;  ///< for the first HEARTBEAT and UGV_MAG_HEADING
  double calibration_timeout_s = 60.0;
  double settle_time_s = 1.0;  ///< after the calibration turn
  /// After arming, before the auto mode: anchor the mission frame here (the keep-alive
  /// with PWM 0 is already on).
  std::function<void()> on_armed;
  std::function<void(const std::string&)> progress;  ///< calibration steps, for the log
};
struct FwStartResult {
  bool ok = false;
  std::string failure;  ///< "no-link", "calibration-failed", "arming-refused", "mode-refused",
                        ///< "interrupted"
  std::string message;  ///< the reason (the firmware's STATUSTEXT when it gave one)
  bool calibrated_here = false;
};
struct FwStopResult {
  int safe = kFwNoAck, disarm = kFwNoAck;  ///< COMMAND_ACK results
  bool ok = false;
};

struct LinkCounters {
  std::uint64_t accepted = 0, bad_checksum = 0, dropped_unsigned = 0, dropped_bad_signature = 0,
                sent = 0;
};

class FirmwareSession {
 public:
  /// Opens the socket and starts the threads; throws LinkError on bad configuration.
  FirmwareSession(const FirmwareLinkConfig& config, TelemetrySink* sink);
  ~FirmwareSession();  ///< stops the threads

  /// The start sequence to SYS_RUN_AUTO; on success the keep-alive drives.
  FwStartResult Start(const FwStartOptions& options);
  /// PWM 0, SYS_SAFE, disarm; each command waits ack_timeout_s x attempts (the
  /// firmware may already be gone when a launch stops everything at once).
  FwStopResult Stop(double ack_timeout_s, int attempts);

  /// SET_ACTUATOR_CONTROL_TARGET now (controls = PWM / 20000); also the keep-alive's command.
  void SendPwm(double pwm_left_us, double pwm_right_us);

  LinkCounters counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The mission frame of a firmware run (ugv/client/mission_frame.h, docs/conventions.md):
/// the world frame is the pose the robot has when the mission starts, placed at `start`;
/// Anchor() records the twin's truth pose and the magnetometer heading at that moment.
class MissionFrame {
 public:
  struct Pose2d {
    double x_m = 0.0, y_m = 0.0, psi_rad = 0.0;
  };
  explicit MissionFrame(const Pose2d& start, std::optional<double> psi_north_rad = std::nullopt);
  ~MissionFrame();
  void Anchor(const std::optional<Pose2d>& truth_now, double heading_now_rad);
  Pose2d Truth(const Pose2d& twin) const;
  double Heading(double heading_rad) const;
  double psi_north_rad() const;

 private:
  struct Impl;  // ugv::client::MissionFrame
  std::unique_ptr<Impl> impl_;
};

}  // namespace ugv_bridge
