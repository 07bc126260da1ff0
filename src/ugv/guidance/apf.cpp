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

const BoundParameterTable<ApfParams>& ApfParameterTable() {
  using P = ApfParams;
  static const BoundParameterTable<P> table(
      "apf",
      {{{"k_att", "1/s", 1.0, Above(0), LogBounds(0.2, 5.0), "K, attractive gain"},
        &FieldOf<&P::k_att>},
       {{"d_m", "m", 1.0, Above(0), LinearBounds(0.2, 3.0),
         "d, quadratic-to-conic switch distance"},
        &FieldOf<&P::d_m>},
       {{"eta", "m^3/s", 0.2, AtLeast(0), LogBounds(0.01, 2.0), "eta, repulsive gain"},
        &FieldOf<&P::eta>},
       {{"rho0_m", "m", 0.8, Above(0), LinearBounds(0.3, 2.0), "rho0, obstacle influence distance"},
        &FieldOf<&P::rho0_m>},
       {{"v_max_m_s", "m/s", 0.45, Above(0), LinearBounds(0.15, 0.6),
         "V_max, speed reference with no heading error"},
        &FieldOf<&P::v_max_m_s>},
       {{"theta_rad", "rad", 1.0, Above(0), LinearBounds(0.2, 2.0),
         "theta, heading error at which V_d = V_max / 2"},
        &FieldOf<&P::theta_rad>},
       {{"h", "", 2.0, Above(0), LinearBounds(1.0, 6.0), "h, sharpness of the speed roll-off"},
        &FieldOf<&P::h>},
       {{"min_distance_m", "m", 0.02, Above(0), kNotTuned,
         "surface distance below which rho is clamped"},
        &FieldOf<&P::min_distance_m>}},
      {{"min_distance_m", "< rho0_m",
        [](const ParameterLookup& v) { return v("min_distance_m") < v("rho0_m"); }}});
  return table;
}

ApfParams::ApfParams() { ApfParameterTable().SetDefaults(*this); }

void ValidateApfParams(const ApfParams& p, const char* where) {
  ApfParameterTable().Check(p, where);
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
