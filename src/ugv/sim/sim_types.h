#pragma once
// Value types of a mission run: how it ended, one logged sample, the metrics.

#include <array>

#include "ugv/control/controller.h"
#include "ugv/core/pose.h"
#include "ugv/model/kinematics.h"
#include "ugv/model/plant.h"

namespace ugv {

/// kPlantFault: the plant returned a non-finite output (e.g. an identified
/// model that diverged); the mission ends there rather than feed NaN on.
enum class Termination { kRunning, kGoal, kCollision, kTimeout, kStuck, kPlantFault };
const char* TerminationName(Termination t);

/// One logged sample (all at t_k; pwm is the command applied from t_k on,
/// wheels what was measured over the preceding sample).
struct SimSample {
  double t_s = 0.0;
  Pose2 truth, nav;
  double v_m_s = 0.0, omega_rad_s = 0.0;
  double v_ref_m_s = 0.0, psi_ref_rad = 0.0;
  Vec2 tracking_point_m;
  WheelSpeeds wheels;
  ControllerOutput control;
  double cross_track_m = 0.0;
  double clearance_m = 0.0;  ///< +inf without obstacles
  bool escaping = false;
  /// With a planner: the recovery running (0 none, 1 replan, 2 spin, 3 back-up, 4 wait:
  /// RecoveryKind) and the carrot the APF followed.
  int recovery = 0;
  Vec2 carrot_m;
};

/// Why a mission ended `stuck` (sim/stop_reason.h explains the causes).
enum class StopCause { kNone, kDeadZone, kBlocked, kOscillating, kNoProgress, kNoPath };
/// "none", "dead-zone", "blocked-by-obstacle", "oscillating", "no-progress", "no-path".
const char* StopCauseName(StopCause c);

struct StopReason {
  StopCause cause = StopCause::kNone;
  double window_s = 0.0;     ///< time since the last progress
  double duration_s = 0.0;   ///< time the commands were inside the dead band (of window_s)
  PwmCommand band_us;        ///< dead-zone: the band
  int obstacle = -1;         ///< blocked: the nearest obstacle
  double clearance_m = 0.0;  ///< blocked: distance to its surface
  double force_ratio = 0.0;  ///< blocked: |F| / |F_att| at the end
  double travelled_m = 0.0;  ///< true path since the last progress
  double progress_m = 0.0;   ///< the detector's progress distance
  int reversals = 0;         ///< sign reversals of omega_c since the last progress
  ControlMode mode = ControlMode::kTrack;  ///< the controller's mode at the end
  /// With a planner: the recoveries run (replan, spin, back-up, wait) and their bound.
  bool planner = false;
  std::array<int, 4> recoveries{};
  int max_recoveries_each = 0;
  Vec2 plan_from_m, goal_m;  ///< no-path: where the last plan started, the goal
  int planned_cells = 0;     ///< no-path: cells the search expanded
  bool map_blocks = false;   ///< blocked: the nearest obstacle is the map
};

struct SimMetrics {
  bool success = false;
  Termination termination = Termination::kRunning;
  double time_s = 0.0;                 ///< elapsed at termination
  double path_length_m = 0.0;          ///< true path
  double max_abs_cross_track_m = 0.0;  ///< from the straight start-goal line
  double rms_cross_track_m = 0.0;
  double min_clearance_m = 0.0;            ///< +inf without obstacles
  double saturation_fraction = 0.0;        ///< steps with any controller saturation or PWM clip
  double omega_saturation_fraction = 0.0;  ///< steps with omega_c at its limit
  double command_total_variation = 0.0;    ///< sum |dv_c| + |domega_c| (chattering)
  double control_effort = 0.0;             ///< sum (duty_L^2 + duty_R^2) Ts [s]
  double final_distance_m = 0.0;           ///< true distance to the goal at the end
  /// The true pose ends within the tolerance. `success` is judged, as on the robot, by
  /// the navigation estimate; on an identified plant without slip the two agree.
  bool true_goal_reached = false;
  int steps = 0;
  int escapes = 0;
  StopReason stop;  ///< set when termination == kStuck
  /// With a planner: the recoveries run (replan, spin, back-up, wait), the number of plans
  /// made (the first one included) and the length of the first [m] (-1 without a path).
  bool planner = false;
  std::array<int, 4> recoveries{};
  int plans = 0;
  double planned_length_m = -1.0;
  /// With the range sensor: the plans made because a sensed obstacle blocked the path (of
  /// `plans`).
  int sensor_replans = 0;
};

}  // namespace ugv
