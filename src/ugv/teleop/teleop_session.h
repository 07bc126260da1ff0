#pragma once
// The session of `ugv teleop` (docs/firmware.md, "Manual driving with ugv teleop"):
// the firmware client (client/firmware_client.h) as a ground station that drives
// SYS_RUN_MANUAL with MANUAL_CONTROL, and what the twin's truth says about the
// drive. The keyboard (apps/ugv/cmd_teleop.cpp), the gamepad (gamepad_driver.h,
// through TeleopTarget) and the ROS joy node all drive through it.

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "ugv/client/firmware_client.h"
#include "ugv/core/pose.h"
#include "ugv/teleop/gamepad_driver.h"
#include "ugv/teleop/stick.h"

namespace ugv::teleop {

/// The drive as the twin's truth (UGV_TRUTH) measured it, from BeginMeasuring on.
struct DriveMeasurement {
  bool truth = false;  ///< any UGV_TRUTH while measuring
  Pose2 start, last;
  double path_m = 0.0, max_speed_m_s = 0.0, final_speed_m_s = 0.0;
  /// Displacement along the heading at the start of driving.
  double forward_m() const;
};

class TeleopSession {
 public:
  /// MANUAL_CONTROL is repeated every 0.1 s (the stick is held); `stop` is the
  /// Ctrl-C flag that ends waits.
  TeleopSession(io::DatagramSocket& socket, const mavlink::LinkConfig& link,
                const std::atomic<bool>* stop);

  /// Heartbeat, magnetometer calibration when needed, arm, SYS_RUN_MANUAL. Throws
  /// std::runtime_error with one line (the firmware's reason when it gave one);
  /// a failed start leaves the firmware disarmed. `no_link` is the message when
  /// the firmware never answers; `progress` gets the calibration's steps.
  void Start(double connect_timeout_s, const std::string& no_link,
             const std::function<void(const std::string&)>& progress);
  /// Waits for the firmware's HEARTBEAT only (the gamepad arms later, on its
  /// button); throws std::runtime_error(no_link) when none comes.
  void Connect(double connect_timeout_s, const std::string& no_link);
  void SetStick(Stick s);
  /// SYS_RUN_AUTO or SYS_RUN_MANUAL while armed; false (reason on stderr) when refused.
  bool SelectMode(mavlink::SystemMode mode);
  void BeginMeasuring();
  /// Zero stick, SYS_SAFE, disarm; false (with the reasons on stderr) when the
  /// firmware did not confirm.
  bool Stop();

  client::Telemetry telemetry() const { return client_.telemetry(); }
  DriveMeasurement measurement() const;
  bool calibrated_now() const { return calibrated_now_; }
  bool armed_by_us() const { return armed_by_us_; }

 private:
  void OnTruth(const mavlink::UgvTruth& t);

  mutable std::mutex mutex_;  // measuring_, m_
  bool measuring_ = false;
  DriveMeasurement m_;
  bool calibrated_now_ = false;
  bool armed_by_us_ = false;
  client::FirmwareClient client_;  // last: its threads call OnTruth
};

/// The session as a gamepad's DriveTarget: Engage is Start (with the given
/// timeouts; the drive is measured from the first one on), Disengage is Stop.
class TeleopTarget final : public DriveTarget {
 public:
  TeleopTarget(TeleopSession& session, double connect_timeout_s, std::string no_link,
               std::function<void(const std::string&)> progress)
      : session_(session),
        connect_timeout_s_(connect_timeout_s),
        no_link_(std::move(no_link)),
        progress_(std::move(progress)) {}
  void Engage() override;
  bool Disengage() override { return session_.Stop(); }
  void SetStick(Stick s) override { session_.SetStick(s); }
  bool SelectAuto(bool autonomous) override;

 private:
  TeleopSession& session_;
  double connect_timeout_s_ = 10.0;
  std::string no_link_;
  std::function<void(const std::string&)> progress_;
};

/// "SYS_SAFE", ... for a HEARTBEAT custom_mode.
inline std::string StateName(std::uint32_t custom_mode) {
  return mavlink::CustomModeName(custom_mode);
}

}  // namespace ugv::teleop
