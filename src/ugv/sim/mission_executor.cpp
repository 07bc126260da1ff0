#include "ugv/sim/mission_executor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/guidance/apf.h"

namespace ugv {

double CrossTrackDistance(const Mission& m, Vec2 p) {
  const Vec2 line = m.goal_m - m.start.Position();
  const double len = line.Norm();
  const Vec2 rel = p - m.start.Position();
  if (len < 1e-12) return rel.Norm();
  return std::fabs(line.x * rel.y - line.y * rel.x) / len;
}

MissionExecutor::MissionExecutor(Mission mission, std::unique_ptr<Controller> controller)
    : mission_(std::move(mission)), controller_(std::move(controller)) {
  UGV_DEMAND(controller_ != nullptr);
  if (mission_.stuck.dead_zone_us >= 0)
    dead_zone_us_ = {mission_.stuck.dead_zone_us, mission_.stuck.dead_zone_us};
  PrepareNavigation(mission_);
  if (PlannerEnabled(mission_)) navigator_ = std::make_unique<Navigator>(mission_);
  Reset();
}

void MissionExecutor::Reset() {
  controller_->Reset();
  stuck_ = StuckState{};
  metrics_ = SimMetrics{};
  metrics_.min_clearance_m = std::numeric_limits<double>::infinity();
  sum_sq_cross_ = 0.0;
  observed_ = 0;
  commands_ = 0;
  last_truth_ = mission_.start;
  last_ = ControllerOutput{};
  stop_.Restart(0.0);
  apf_goal_ = mission_.goal_m;
  if (navigator_ != nullptr) navigator_->Reset();
}

double MissionExecutor::Observe(const ExecutorMeasurement& m) {
  const double cross = CrossTrackDistance(mission_, m.truth.Position());
  metrics_.max_abs_cross_track_m = std::max(metrics_.max_abs_cross_track_m, cross);
  sum_sq_cross_ += cross * cross;
  const double clearance = ObstacleClearance(mission_, m.truth.Position());
  metrics_.min_clearance_m = std::min(metrics_.min_clearance_m, clearance);
  metrics_.path_length_m += (m.truth.Position() - last_truth_.Position()).Norm();
  last_truth_ = m.truth;
  ++observed_;
  return clearance;
}

void MissionExecutor::Finish(Termination t, const ExecutorMeasurement& m) {
  metrics_.termination = t;
  metrics_.success = t == Termination::kGoal;
  metrics_.time_s = m.t_s;
  metrics_.final_distance_m = (m.truth.Position() - mission_.goal_m).Norm();
  metrics_.steps = commands_;
  metrics_.rms_cross_track_m = observed_ > 0 ? std::sqrt(sum_sq_cross_ / observed_) : 0.0;
  metrics_.saturation_fraction = commands_ > 0 ? metrics_.saturation_fraction / commands_ : 0.0;
  metrics_.omega_saturation_fraction =
      commands_ > 0 ? metrics_.omega_saturation_fraction / commands_ : 0.0;
  metrics_.true_goal_reached = metrics_.final_distance_m <= mission_.goal_tolerance_m;
  metrics_.escapes = stuck_.escapes;
  if (navigator_ != nullptr) {
    metrics_.planner = true;
    metrics_.recoveries = navigator_->recoveries();
    metrics_.plans = 1 + navigator_->replans();
    const PlanResult& first = mission_.world->initial;
    metrics_.planned_length_m = first.found() ? first.length_m : -1.0;
    metrics_.sensor_replans = navigator_->sensor_replans();
  }
}

void MissionExecutor::Abort(const ExecutorMeasurement& m) {
  if (finished()) return;
  Observe(m);
  Finish(Termination::kTimeout, m);
  metrics_.success = false;
}

void MissionExecutor::Fault(const ExecutorMeasurement& m) {
  if (finished()) return;
  Finish(Termination::kPlantFault, m);
}

StuckVerdict MissionExecutor::Detect(const ExecutorMeasurement& m) {
  if (navigator_ != nullptr) return DetectWithPlanner(m);
  const double nav_distance = (m.nav.Position() - mission_.goal_m).Norm();
  StuckState next;
  const StuckVerdict verdict = StuckStep(mission_.stuck, stuck_, m.t_s, nav_distance, &next);
  if (!stuck_.initialized || next.best_time_s != stuck_.best_time_s) stop_.Restart(m.t_s);
  stuck_ = next;
  return verdict;
}

// With a planner: progress along the path and the progress checker; a stuck robot starts
// the next recovery, and the mission ends stuck only when none is left.
StuckVerdict MissionExecutor::DetectWithPlanner(const ExecutorMeasurement& m) {
  bool restarted = false;
  const StuckVerdict verdict =
      navigator_->CheckProgress(mission_.stuck, stuck_, m.t_s, m.nav, &restarted);
  if (restarted) stop_.Restart(m.t_s);
  return verdict;
}

StopReason MissionExecutor::ExplainStop(const ExecutorMeasurement& m) const {
  StopReason r = stop_.Explain(mission_, m.t_s, m.nav, dead_zone_us_, apf_goal_);
  if (navigator_ == nullptr) return r;
  r.planner = true;
  r.recoveries = navigator_->recoveries();
  r.max_recoveries_each = mission_.navigation.recovery.max_each;
  const PlanResult& plan = navigator_->plan();
  if (!plan.found()) {
    r.cause = StopCause::kNoPath;
    r.plan_from_m = navigator_->plan_start();
    r.goal_m = mission_.goal_m;
    r.planned_cells = plan.expanded;
  }
  return r;
}

// Guidance and control of one running step: the APF towards the goal (or the carrot),
// the controller's command, or a recovery's.
void MissionExecutor::Command(const ExecutorMeasurement& m, SimSample& s) {
  Vec2 goal = mission_.goal_m;
  if (navigator_ != nullptr) {
    const NavigatorCommand cmd = navigator_->Step(m.t_s, m.nav);
    s.recovery = static_cast<int>(cmd.recovery);
    s.carrot_m = cmd.carrot;
    if (cmd.resumed) {
      controller_->Reset();
      stuck_ = StuckState{};
      stop_.Restart(m.t_s);
    }
    if (cmd.direct) {
      s.control = cmd.output;
      s.v_ref_m_s = 0.0;
      s.psi_ref_rad = m.nav.psi_rad;
      s.tracking_point_m = m.nav.Position();
      return;
    }
    goal = cmd.apf_goal;
  }
  apf_goal_ = goal;
  const std::vector<Obstacle>* repulsed = &mission_.obstacles;
  Obstacle sensed;
  if (navigator_ != nullptr &&
      navigator_->NearestSensed(m.nav.Position(),
                                mission_.apf.rho0_m + 0.5 * mission_.navigation.resolution_m,
                                &sensed)) {
    with_sensed_ = mission_.obstacles;
    with_sensed_.push_back(sensed);
    repulsed = &with_sensed_;
  }
  const ApfReference ref = ComputeApf(mission_.apf, m.nav, goal, *repulsed, s.escaping);
  s.v_ref_m_s = ref.v_ref_m_s;
  s.psi_ref_rad = ref.psi_ref_rad;
  s.tracking_point_m = TrackingPoint(m.nav, ref.v_ref_m_s, ref.psi_ref_rad, mission_.sample_time_s);
  ControllerInput in;
  in.pose = m.nav;
  in.v_m_s = m.twist.v_m_s;
  in.omega_rad_s = m.twist.omega_rad_s;
  in.velocity_world_m_s = m.nav.BodyToWorld({m.twist.v_m_s, 0.0});
  in.v_ref_m_s = ref.v_ref_m_s;
  in.psi_ref_rad = ref.psi_ref_rad;
  s.control = controller_->Compute(in);
}

Termination MissionExecutor::Step(const ExecutorMeasurement& m, SimSample* sample) {
  UGV_DEMAND(!finished());
  const double ts = mission_.sample_time_s;
  const double path_step = (m.truth.Position() - last_truth_.Position()).Norm();
  const double clearance = Observe(m);
  const double nav_distance = (m.nav.Position() - mission_.goal_m).Norm();
  if (navigator_ != nullptr && m.scan != nullptr &&
      navigator_->ObserveScan(*m.scan, m.nav, m.t_s)) {
    stuck_ = StuckState{};  // a new path: its distance to go starts again
    stop_.Restart(m.t_s);
  }
  const StuckVerdict verdict = Detect(m);
  Termination end = Termination::kRunning;
  if (clearance < mission_.collision_radius_m) {
    end = Termination::kCollision;
  } else if (nav_distance <= mission_.goal_tolerance_m) {
    end = Termination::kGoal;
  } else if (m.t_s >= mission_.timeout_s - 1e-9) {
    end = Termination::kTimeout;
  } else if (verdict == StuckVerdict::kStuck) {
    end = Termination::kStuck;
  }

  SimSample s;
  s.t_s = m.t_s;
  s.truth = m.truth;
  s.nav = m.nav;
  s.v_m_s = m.twist.v_m_s;
  s.omega_rad_s = m.twist.omega_rad_s;
  s.wheels = m.wheels;
  s.cross_track_m = CrossTrackDistance(mission_, m.truth.Position());
  s.clearance_m = clearance;
  if (end != Termination::kRunning) {
    Finish(end, m);
    if (end == Termination::kStuck) metrics_.stop = ExplainStop(m);
    if (sample != nullptr) *sample = s;
    return end;
  }

  s.escaping = verdict == StuckVerdict::kEscaping;
  Command(m, s);
  stop_.Observe(path_step, s.control, dead_zone_us_);

  const ControllerOutput& c = s.control;
  if (c.diag.Saturated()) metrics_.saturation_fraction += 1.0;  // counts until Finish()
  if (c.diag.omega_saturated) metrics_.omega_saturation_fraction += 1.0;
  if (commands_ > 0)
    metrics_.command_total_variation +=
        std::fabs(c.v_cmd - last_.v_cmd) + std::fabs(c.omega_cmd - last_.omega_cmd);
  const double dl = c.pwm.left_us / 20000.0, dr = c.pwm.right_us / 20000.0;
  metrics_.control_effort += (dl * dl + dr * dr) * ts;
  last_ = c;
  ++commands_;
  if (sample != nullptr) *sample = s;
  return Termination::kRunning;
}

}  // namespace ugv
