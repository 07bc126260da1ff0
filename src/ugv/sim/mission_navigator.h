#pragma once
// The navigator of a mission with a planner (docs/navigation.md): it follows the plan
// with a carrot, checks progress and runs the bounded recovery sequence. The mission
// executor asks it, each step, for the point the APF attracts to, or (during a
// recovery) for the command itself.
//
// Stuck, with a planner: the stuck detector (StuckStep) on the distance still to go
// along the path (the remaining arc length plus the offset from the path), or the
// progress checker (ProgressCheckerParams). Each time, the next recovery that has not
// run max_each times starts, in the order replan, spin, back up, wait:
//   replan   the path planned again from the robot's pose;
//   spin     turn in place by spin_angle_rad towards the carrot (both tracks at
//            spin_pwm_us, opposite signs), at most spin_timeout_s;
//   back-up  reverse backup_distance_m at backup_pwm_us, at most backup_timeout_s, when
//            the costmap is clear behind the robot (else skipped);
//   wait     zero PWM for wait_s.
// After every behaviour the path is planned again and the controller reset. When all
// are spent the mission ends stuck, its stop reason listing the recoveries run.

#include <array>

#include "ugv/control/controller.h"
#include "ugv/guidance/path_follower.h"
#include "ugv/navigation/obstacle_layer.h"
#include "ugv/sim/mission.h"

namespace ugv {

class ProgressChecker {
 public:
  void Reset(double t_s, Vec2 q);
  /// True when the robot stayed within the radius for longer than the allowance.
  bool Stuck(const ProgressCheckerParams& p, double t_s, Vec2 q);

 private:
  Vec2 base_;
  double base_t_s_ = 0.0;
};

struct NavigatorCommand {
  RecoveryKind recovery = RecoveryKind::kNone;  ///< the behaviour running this step
  bool direct = false;                          ///< apply `output` (a recovery), not the controller
  bool resumed = false;     ///< a recovery ended: reset the controller and the detectors
  ControllerOutput output;  ///< when direct
  Vec2 apf_goal;            ///< otherwise: the APF attracts here
  Vec2 carrot;              ///< the carrot (the goal without a path)
};

class Navigator {
 public:
  /// `m.world` must be built (PrepareNavigation).
  explicit Navigator(const Mission& m);
  void Reset();
  /// The distance still to go along the path from q (the straight distance without one).
  double ToGo(Vec2 q);
  /// A recovery starts at (t, nav); false when every one has run max_each times.
  bool StartRecovery(double t_s, const Pose2& nav);
  /// The stuck detection with a planner: StuckStep on the distance still to go along the
  /// path (`stuck`, the caller's state, restarts on a replan; `restarted`, when given, says
  /// whether its best progress changed or it started again) and the progress checker; a
  /// stuck robot starts the next recovery. kStuck only when none is left; while a recovery
  /// runs, kProgressing.
  StuckVerdict CheckProgress(const StuckParams& params, StuckState& stuck, double t_s,
                             const Pose2& nav, bool* restarted = nullptr);
  NavigatorCommand Step(double t_s, const Pose2& nav);
  /// A range scan taken at `nav` (time t_s) marks and clears the obstacle layer (navigation/
  /// obstacle_layer.h). When a newly marked cell, not in the costmap of the current path,
  /// lies within the collision radius of the path still ahead, or within
  /// scanner.replan_clearance_m of it and scanner.replan_period_s after the last such plan
  /// (or there is no path), the costmap is built again with the layer's cells occupied and
  /// the path planned again from nav. True when it planned again.
  bool ObserveScan(const LaserScan& scan, const Pose2& nav, double t_s);
  /// Plans made because a sensed obstacle blocked the path (counted in replans() too).
  int sensor_replans() const { return sensor_replans_; }
  /// The costmap plans are made on: the mission's, or rebuilt with the sensed obstacles.
  const Costmap& costmap() const { return *costmap_; }
  const ObstacleLayer* obstacle_layer() const { return layer_.get(); }
  /// The sensed cell nearest to q within `radius_m`, as a circle of half a cell (the APF's
  /// local avoidance of what the map lacks); false when there is none.
  bool NearestSensed(Vec2 q, double radius_m, Obstacle* out) const;
  bool recovering() const { return active_ != RecoveryKind::kNone; }
  const std::array<int, kRecoveryKinds>& recoveries() const { return counts_; }
  /// The last plan (from the start, or the last replan).
  const PlanResult& plan() const { return plan_; }
  Vec2 plan_start() const { return plan_start_; }
  ProgressChecker& progress() { return progress_; }
  int replans() const { return replans_; }

 private:
  void Replan(Vec2 from);
  /// Projects q on the path from the last projection (once per position).
  void ProjectOnPath(Vec2 q);
  bool RecoveryDone(double t_s, const Pose2& nav) const;
  ControllerOutput RecoveryOutput() const;
  bool BackUpClear(const Pose2& nav) const;

  std::shared_ptr<const NavigationWorld> world_;
  std::shared_ptr<const Costmap> costmap_;  ///< world_'s, or rebuilt with layer_
  std::unique_ptr<ObstacleLayer> layer_;    ///< from the first scan on
  RangeSensorParams scanner_;
  int sensor_replans_ = 0;
  double last_sensor_replan_s_ = -1e9;
  NavigationParams params_;
  Vec2 goal_;
  double collision_radius_m_;
  double conic_distance_m_;
  PlanResult plan_;
  Path path_;
  bool has_path_ = false;
  Vec2 plan_start_;
  PathProjection at_;
  bool projected_ = false;  ///< at_ is the projection of projected_q_
  Vec2 projected_q_;
  ProgressChecker progress_;
  std::array<int, kRecoveryKinds> counts_{};
  int started_ = 0;
  int replans_ = 0;
  RecoveryKind active_ = RecoveryKind::kNone;
  double active_since_s_ = 0.0;
  Pose2 active_from_;
  double turned_rad_ = 0.0;
  double last_psi_ = 0.0;
  double spin_sign_ = 1.0;
  bool skip_ = false;
};

}  // namespace ugv
