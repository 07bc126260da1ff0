#pragma once
// The guidance-and-control half of one mission step, shared by every place a
// mission runs — the closed-loop simulator, the companion process on the
// robot, and the ROS nodes — so that they agree on end conditions, references,
// commands and metrics:
//
//   1. metrics on the true pose (cross-track from the straight start-goal
//      line, clearance to obstacle surfaces, path length);
//   2. end conditions: collision (true centre within collision_radius_m of an
//      obstacle surface, unmapped obstacles included), goal (navigation estimate within the
//      tolerance, as on the robot), timeout, stuck (StuckStep);
//   3. guidance: (V_d, psi_d) = APF(navigation pose), vortex field while escaping;
//      with a planner (sim/mission_navigator.h) the APF attracts to the carrot on the
//      path, and a stuck robot runs the recovery sequence before the mission ends stuck;
//   4. control: the controller's command for [t, t + Ts) (during a recovery, the
//      recovery's own command).
// Where no ground truth exists, the caller passes the navigation pose as truth.

#include <memory>

#include "ugv/control/controller.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_navigator.h"
#include "ugv/sim/sim_types.h"
#include "ugv/sim/stop_reason.h"

namespace ugv {

struct ExecutorMeasurement {
  double t_s = 0.0;    ///< time since the mission started
  Pose2 nav;           ///< navigation estimate (odometry, EKF)
  BodyTwist twist;     ///< estimated body twist
  Pose2 truth;         ///< ground truth (or the estimate where none is known)
  WheelSpeeds wheels;  ///< measured over the preceding sample (for the log)
  /// A range scan taken at t_s (null: none); the navigator marks the obstacles it sees
  /// (Navigator::ObserveScan).
  const LaserScan* scan = nullptr;
};

/// Straight-line cross-track distance of p from the mission's start-goal line [m].
double CrossTrackDistance(const Mission& m, Vec2 p);

class MissionExecutor {
 public:
  MissionExecutor(Mission mission, std::unique_ptr<Controller> controller);

  /// Back to the mission start.
  void Reset();
  /// One sample. Returns kRunning with sample->control holding the command to
  /// apply from t on, or the termination (the mission is then finished).
  Termination Step(const ExecutorMeasurement& m, SimSample* sample);
  /// Ends the mission from outside (e.g. the link to the robot was lost); the
  /// caller reports its own reason beside the metrics.
  void Abort(const ExecutorMeasurement& m);
  /// Ends the mission because the plant failed (a non-finite output).
  void Fault(const ExecutorMeasurement& m);
  /// The motors' PWM dead band per side, in command units, for explaining a stuck end
  /// (StopDiagnostics). Default: the mission's stuck.dead_zone_us on both sides when
  /// set, else none (no dead-zone diagnosis). Kept across Reset().
  void SetDeadZone(PwmCommand band_us) { dead_zone_us_ = band_us; }
  PwmCommand dead_zone() const { return dead_zone_us_; }

  bool finished() const { return metrics_.termination != Termination::kRunning; }
  const SimMetrics& metrics() const { return metrics_; }
  const Mission& mission() const { return mission_; }
  const Controller& controller() const { return *controller_; }
  /// The navigator when the mission has a planner (PlannerEnabled), else null.
  const Navigator* navigator() const { return navigator_.get(); }

 private:
  /// Updates the metrics with the sample; returns the true clearance.
  double Observe(const ExecutorMeasurement& m);
  void Finish(Termination t, const ExecutorMeasurement& m);
  StuckVerdict Detect(const ExecutorMeasurement& m);
  StuckVerdict DetectWithPlanner(const ExecutorMeasurement& m);
  StopReason ExplainStop(const ExecutorMeasurement& m) const;
  void Command(const ExecutorMeasurement& m, SimSample& s);

  Mission mission_;
  std::unique_ptr<Controller> controller_;
  StuckState stuck_;
  SimMetrics metrics_;
  double sum_sq_cross_ = 0.0;
  int observed_ = 0;
  int commands_ = 0;
  Pose2 last_truth_;
  ControllerOutput last_;
  StopDiagnostics stop_;
  PwmCommand dead_zone_us_;
  std::unique_ptr<Navigator> navigator_;
  Vec2 apf_goal_;                      ///< the point the APF attracted to in the last step
  std::vector<Obstacle> with_sensed_;  ///< the mission's circles and the nearest sensed cell
};

}  // namespace ugv
