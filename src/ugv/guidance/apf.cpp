#include "ugv/guidance/apf.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

void Require(bool ok, const char* where, const char* name, double value, const char* range) {
  if (!ok)
    throw InputError(fmt::format("{}: {} = {} is out of range ({})", where, name, value, range));
}

// Surface distance rho and the unit gradient direction of one obstacle at q.
struct SurfaceDistance {
  double rho_m;
  Vec2 grad;
};

SurfaceDistance Surface(const ApfParams& p, Vec2 q, const Obstacle& obs) {
  const Vec2 diff = q - obs.position_m;
  const double centre = diff.Norm();
  // On the obstacle's centre the direction is undefined; push along +x rather than produce NaN.
  const Vec2 grad = centre > 1e-12 ? (1.0 / centre) * diff : Vec2{1.0, 0.0};
  return {std::max(centre - obs.radius_m, p.min_distance_m), grad};
}

}  // namespace

void ValidateApfParams(const ApfParams& p, const char* where) {
  Require(p.k_att > 0 && std::isfinite(p.k_att), where, "k_att", p.k_att, "> 0");
  Require(p.d_m > 0 && std::isfinite(p.d_m), where, "d_m", p.d_m, "> 0");
  Require(p.eta >= 0 && std::isfinite(p.eta), where, "eta", p.eta, ">= 0");
  Require(p.rho0_m > 0 && std::isfinite(p.rho0_m), where, "rho0_m", p.rho0_m, "> 0");
  Require(p.v_max_m_s > 0 && std::isfinite(p.v_max_m_s), where, "v_max_m_s", p.v_max_m_s, "> 0");
  Require(p.theta_rad > 0 && std::isfinite(p.theta_rad), where, "theta_rad", p.theta_rad, "> 0");
  Require(p.h > 0 && std::isfinite(p.h), where, "h", p.h, "> 0");
  Require(p.min_distance_m > 0 && p.min_distance_m < p.rho0_m, where, "min_distance_m",
          p.min_distance_m, "> 0 and < rho0_m");
}

Vec2 AttractiveForce(const ApfParams& p, Vec2 q, Vec2 goal) {
  const Vec2 e = q - goal;
  const double rho_f = e.Norm();
  if (rho_f <= p.d_m) return -p.k_att * e;
  return (-p.d_m * p.k_att / rho_f) * e;
}

Vec2 RepulsiveForce(const ApfParams& p, Vec2 q, const Obstacle& obs, bool vortex) {
  const SurfaceDistance s = Surface(p, q, obs);
  if (s.rho_m > p.rho0_m) return {};
  const double mag = p.eta * (1.0 / s.rho_m - 1.0 / p.rho0_m) / (s.rho_m * s.rho_m);
  const Vec2 f = mag * s.grad;
  return vortex ? Vec2{-f.y, f.x} : f;
}

double Potential(const ApfParams& p, Vec2 q, Vec2 goal, std::span<const Obstacle> obstacles) {
  const double rho_f = (q - goal).Norm();
  double u = rho_f <= p.d_m ? 0.5 * p.k_att * rho_f * rho_f
                            : p.d_m * p.k_att * rho_f - 0.5 * p.k_att * p.d_m * p.d_m;
  for (const Obstacle& obs : obstacles) {
    const SurfaceDistance s = Surface(p, q, obs);
    if (s.rho_m > p.rho0_m) continue;
    const double a = 1.0 / s.rho_m - 1.0 / p.rho0_m;
    u += 0.5 * p.eta * a * a;
  }
  return u;
}

ApfReference ComputeApf(const ApfParams& p, const Pose2& pose, Vec2 goal,
                        std::span<const Obstacle> obstacles, bool vortex) {
  ApfReference r;
  const Vec2 q = pose.Position();
  r.force_att = AttractiveForce(p, q, goal);
  r.force = r.force_att;
  for (const Obstacle& obs : obstacles) r.force = r.force + RepulsiveForce(p, q, obs, vortex);
  // At an exact equilibrium atan2(0, 0) = 0 would be arbitrary; keep the current heading instead.
  const bool zero = r.force.x == 0.0 && r.force.y == 0.0;
  r.psi_ref_rad = zero ? pose.psi_rad : WrapAngle(std::atan2(r.force.y, r.force.x));
  const double delta = std::fabs(AngleDiff(r.psi_ref_rad, pose.psi_rad));
  const double th = std::pow(p.theta_rad, p.h);
  r.v_ref_m_s = p.v_max_m_s * th / (th + std::pow(delta, p.h));
  return r;
}

void ValidateStuckParams(const StuckParams& p, const char* where) {
  Require(p.window_s > 0 && std::isfinite(p.window_s), where, "window_s", p.window_s, "> 0");
  Require(p.progress_m > 0 && std::isfinite(p.progress_m), where, "progress_m", p.progress_m,
          "> 0");
  Require(p.escape_duration_s > 0 && std::isfinite(p.escape_duration_s), where, "escape_duration_s",
          p.escape_duration_s, "> 0");
  Require(p.max_escapes >= 0, where, "max_escapes", p.max_escapes, ">= 0");
  Require(std::isfinite(p.dead_zone_us), where, "dead_zone_us", p.dead_zone_us, "finite");
}

StuckVerdict StuckStep(const StuckParams& p, const StuckState& s, double time_s,
                       double distance_to_goal_m, StuckState* next) {
  StuckState n = s;
  if (!n.initialized) {
    n = StuckState{};
    n.initialized = true;
    n.best_distance_m = distance_to_goal_m;
    n.best_time_s = time_s;
  }
  StuckVerdict verdict = StuckVerdict::kProgressing;
  if (distance_to_goal_m < n.best_distance_m - p.progress_m) {
    n.best_distance_m = distance_to_goal_m;
    n.best_time_s = time_s;
  }
  if (time_s < n.escape_until_s) {
    // Progress is judged afresh from where the escape manoeuvre ends.
    n.best_distance_m = distance_to_goal_m;
    n.best_time_s = time_s;
    verdict = StuckVerdict::kEscaping;
  } else if (time_s - n.best_time_s > p.window_s) {
    if (p.escape && n.escapes < p.max_escapes) {
      ++n.escapes;
      n.escape_until_s = time_s + p.escape_duration_s;
      n.best_distance_m = distance_to_goal_m;
      n.best_time_s = time_s;
      verdict = StuckVerdict::kEscaping;
    } else {
      verdict = StuckVerdict::kStuck;
    }
  }
  *next = n;
  return verdict;
}

}  // namespace ugv
