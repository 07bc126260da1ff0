#pragma once
// The companion computer's GNC process (docs/sitl.md, thesis ch. 5): it talks
// MAVLink v2 to the firmware, estimates the pose with the EKF from the
// telemetry (wheel distances, gyro, calibrated magnetometer heading), and runs
// the mission — APF guidance and the controller chosen by name — through the
// same MissionExecutor as the simulator, sending PWM commands at Ts.
//
// Sequence (client/firmware_client.h, Start and Stop): wait for the firmware's
// HEARTBEAT -> magnetometer calibration (COMMAND_LONG 241) if the firmware has none
// -> arm (400) -> auto mode (176) -> control loop -> zero PWM, safe mode, disarm.
// The client's heartbeats go out at 1 Hz throughout, so the firmware's link-loss
// failsafe sees a live companion. Telemetry feeds the EKF on the client's receive
// thread; the control loop runs on the caller's thread at Ts.
//
// Frames: the mission frame is the robot's body frame at mission start
// (docs/conventions.md). Headings from the magnetometer and the firmware's ground truth
// (when it publishes UGV_TRUTH) are expressed in it relative to their values
// at mission start.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ugv/control/controller.h"
#include "ugv/io/datagram.h"
#include "ugv/mavlink/link.h"
#include "ugv/navigation/ekf.h"
#include "ugv/sim/mission_executor.h"

namespace ugv::companion {

/// The companion's MAVLink identity: system 2, MAV_COMP_ID_ONBOARD_COMPUTER (191).
inline mavlink::LinkConfig CompanionLinkConfig() {
  mavlink::LinkConfig c;
  c.sysid = 2;
  c.compid = 191;
  return c;
}

struct CompanionOptions {
  Mission mission;
  /// Resolved for the mission (MissionController(mission, name)): the typed settings it runs.
  ControllerConfig controller = ResolveController("smc");
  EkfParams ekf;
  mavlink::LinkConfig link = CompanionLinkConfig();
  std::uint8_t target_sysid = 1;
  double wheel_radius_m = 0.025;  ///< radius the firmware's WHEEL_DISTANCE uses
  double link_wait_s = 10.0;      ///< for the firmware's first HEARTBEAT
  double ack_timeout_s = 1.0;     ///< per attempt
  int command_attempts = 3;
  bool calibrate = true;  ///< calibrate the magnetometer when the firmware has none
  double calibration_timeout_s = 60.0;
  double telemetry_timeout_s = 1.0;  ///< no telemetry this long during the mission = link lost
  bool use_heading = true;           ///< EKF heading corrections from the magnetometer
  /// Global navigation (docs/navigation.md, "Maps and the global planner"): "grid",
  /// "none", or "" for the mission's own `planner:` key; a map_server YAML, or "" for
  /// the mission's own `map:` key. The constructor applies them (ApplyNavigationRequest).
  std::string planner;
  std::string map;
  /// The firmware's clock runs K times faster than real time (ugv-firmware
  /// --time-scale K): the control loop steps every Ts / K of wall time. In [1, 64].
  double time_scale = 1.0;
  const std::atomic<bool>* stop = nullptr;
};

/// Sets `planner` ("grid" | "none"; "" keeps the mission's) and the map (a map_server
/// YAML; "" keeps the mission's) on the mission and builds its navigation world (the
/// inflated costmap and the plan from the start, PrepareNavigation). Bad values are
/// InputErrors naming --planner or --map (a map that makes the mission impossible, e.g.
/// its start on an occupied cell, names --map and the mission).
void ApplyNavigationRequest(Mission& m, const std::string& planner, const std::string& map);

struct CompanionSample {
  SimSample sim;         ///< references, commands, true and estimated pose (mission frame)
  OdometryEstimate ekf;  ///< the EKF's output at the step
  bool truth_valid = false;
};

struct CompanionResult {
  /// "goal", "collision", "timeout", "stuck" (the mission's end), or what stopped it
  /// early: "no-link", "calibration-failed", "arming-refused", "mode-refused",
  /// "link-lost", "firmware-failsafe", "interrupted".
  std::string termination;
  std::string message;  ///< the reason, e.g. the firmware's STATUSTEXT
  /// The mission ran (armed, auto mode): only then do `metrics` hold measurements.
  bool mission_started = false;
  SimMetrics metrics;
  bool truth_available = false;
  double ekf_rms_position_error_m = NAN;  ///< NaN: not measured (no truth or no step)
  double ekf_max_position_error_m = NAN;
  int ekf_rejected = 0;          ///< gated or non-finite measurements
  bool calibrated_here = false;  ///< this run calibrated the magnetometer
  std::vector<CompanionSample> trace;
  std::vector<std::string> status_texts;  ///< whole texts (chunked STATUSTEXTs reassembled)
  /// With a planner: the plan from the start and the last one (after a replan), in the
  /// mission frame; empty when none was found.
  std::vector<Vec2> planned_path, last_path;
  bool ok() const { return termination == "goal"; }
};

class Companion {
 public:
  Companion(io::DatagramSocket& socket, CompanionOptions options);
  CompanionResult Run();

 private:
  class Session;
  io::DatagramSocket& socket_;
  CompanionOptions options_;
};

/// Writes the trace as CSV (one row per control step); with a planner it has the
/// columns recovery (0 none, 1 replan, 2 spin, 3 back-up, 4 wait), carrot_x_m, carrot_y_m.
void WriteCompanionTrace(const std::string& path, const CompanionResult& r);
/// A planned path as a CSV of x_m, y_m (for the plots).
void WritePathCsv(const std::string& path, const std::vector<Vec2>& points);

}  // namespace ugv::companion
