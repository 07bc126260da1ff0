#include "ugv/sim/stop_reason.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/guidance/apf.h"

namespace ugv {

const char* StopCauseName(StopCause c) {
  switch (c) {
    case StopCause::kNone:
      return "none";
    case StopCause::kDeadZone:
      return "dead-zone";
    case StopCause::kBlocked:
      return "blocked-by-obstacle";
    case StopCause::kOscillating:
      return "oscillating";
    case StopCause::kNoProgress:
      return "no-progress";
    case StopCause::kNoPath:
      return "no-path";
  }
  return "?";
}

std::string StopReasonText(const StopReason& r) {
  std::string text;
  switch (r.cause) {
    case StopCause::kNone:
      return "";
    case StopCause::kDeadZone:
      text = fmt::format(
          "commands inside the motors' dead zone (|PWM_L| < {:.0f} us, |PWM_R| < {:.0f} us) for "
          "{:.1f} s of the last {:.1f} s: the tracks barely move",
          r.band_us.left_us, r.band_us.right_us, r.duration_s, r.window_s);
      break;
    case StopCause::kBlocked:
      text = fmt::format(
          "blocked by {} ({:.2f} m from its surface): the APF repulsion cancels the "
          "attraction (|F| = {:.2f} |F_att|, a local minimum of the potential)",
          r.map_blocks ? "the map" : fmt::format("obstacles[{}]", r.obstacle), r.clearance_m,
          r.force_ratio);
      break;
    case StopCause::kOscillating:
      text = fmt::format(
          "oscillating: the turn command reversed {} times and the robot travelled {:.2f} m in "
          "{:.1f} s without getting {} m closer to the goal",
          r.reversals, r.travelled_m, r.window_s, r.progress_m);
      break;
    case StopCause::kNoProgress:
      text = fmt::format(
          "no progress: {:.2f} m travelled in {:.1f} s without getting {} m closer "
          "to the goal",
          r.travelled_m, r.window_s, r.progress_m);
      break;
    case StopCause::kNoPath:
      text = fmt::format(
          "no path from ({:.2f}, {:.2f}) to the goal ({:.2f}, {:.2f}): every route is blocked "
          "on the grid inflated by the robot's radius ({} cells searched)",
          r.plan_from_m.x, r.plan_from_m.y, r.goal_m.x, r.goal_m.y, r.planned_cells);
      break;
  }
  if (r.mode == ControlMode::kTurnInPlace && r.cause != StopCause::kNoPath)
    text += " (the controller was turning in place)";
  if (r.planner)
    text += fmt::format(
        "; recoveries run: replan {}, spin {}, back-up {}, wait {} (at most {} each)",
        r.recoveries[0], r.recoveries[1], r.recoveries[2], r.recoveries[3], r.max_recoveries_each);
  return text;
}

void StopDiagnostics::Restart(double t_s) {
  since_s_ = t_s;
  inside_steps_ = 0;
  travelled_m_ = 0.0;
  reversals_ = 0;
  last_turn_sign_ = 0.0;
}

void StopDiagnostics::Observe(double path_step_m, const ControllerOutput& c, PwmCommand band_us) {
  travelled_m_ += path_step_m;
  inside_steps_ +=
      std::fabs(c.pwm.left_us) < band_us.left_us && std::fabs(c.pwm.right_us) < band_us.right_us;
  const double sign = c.omega_cmd > 0.0 ? 1.0 : (c.omega_cmd < 0.0 ? -1.0 : 0.0);
  if (sign != 0.0) {
    if (last_turn_sign_ != 0.0 && sign != last_turn_sign_) ++reversals_;
    last_turn_sign_ = sign;
  }
  mode_ = c.diag.mode;
}

StopReason StopDiagnostics::Explain(const Mission& m, double t_s, const Pose2& nav,
                                    PwmCommand band_us) const {
  return Explain(m, t_s, nav, band_us, m.goal_m);
}

StopReason StopDiagnostics::Explain(const Mission& m, double t_s, const Pose2& nav,
                                    PwmCommand band_us, Vec2 apf_goal) const {
  StopReason r;
  r.window_s = t_s - since_s_;
  r.travelled_m = travelled_m_;
  r.progress_m = m.stuck.progress_m;
  r.reversals = reversals_;
  r.mode = mode_;
  r.duration_s = inside_steps_ * m.sample_time_s;
  if (r.duration_s >= 0.5 * r.window_s) {
    r.cause = StopCause::kDeadZone;
    r.band_us = band_us;
    return r;
  }
  std::size_t nearest = 0;
  // The obstacles the APF repulses and the map: an unmapped one cannot hold it in a minimum.
  const double clearance = ObstacleClearance(m, nav.Position(), &nearest, false);
  if (clearance < m.apf.rho0_m) {
    const ApfReference ref = ComputeApf(m.apf, nav, apf_goal, m.obstacles);
    const double attraction = ref.force_att.Norm();
    const double ratio = attraction > 0.0 ? ref.force.Norm() / attraction : 0.0;
    if (ratio < 0.5) {
      r.cause = StopCause::kBlocked;
      r.obstacle = static_cast<int>(nearest);
      r.map_blocks = nearest >= m.obstacles.size() + m.unmapped_obstacles.size();
      r.clearance_m = clearance;
      r.force_ratio = ratio;
      return r;
    }
  }
  r.cause = reversals_ >= kOscillationReversals && travelled_m_ > m.stuck.progress_m
                ? StopCause::kOscillating
                : StopCause::kNoProgress;
  return r;
}

}  // namespace ugv
