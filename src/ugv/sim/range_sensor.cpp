#include "ugv/sim/range_sensor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission_navigation.h"

namespace ugv {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void Check(bool ok, const std::string& where, const char* key, double v, const char* range) {
  if (!ok) throw InputError(fmt::format("{}: scanner: {} = {} must be {}", where, key, v, range));
}

// Sphere tracing on the map's distance field (see the header comment).
double RayMap(const Costmap& map, Vec2 o, Vec2 u, double range_max_m) {
  const double res = map.grid.resolution_m;
  const double slack = res * std::sqrt(0.5);
  for (double t = 0.0; t <= range_max_m;) {
    const double d = map.DistanceAt(o + t * u);
    if (!std::isfinite(d)) return kInf;  // off the map
    if (d <= 0.0) return t;
    t += std::max(d - slack, 0.5 * res);
  }
  return kInf;
}

}  // namespace

void ValidateRangeSensorParams(const RangeSensorParams& p, const std::string& where) {
  Check(p.beams >= 1 && p.beams <= 4096, where, "beams", p.beams, "in [1, 4096]");
  Check(p.fov_rad > 0 && p.fov_rad <= kTwoPi + 1e-9, where, "fov_rad", p.fov_rad, "in (0, 2 pi]");
  Check(std::isfinite(p.range_min_m) && p.range_min_m >= 0, where, "range_min_m", p.range_min_m,
        ">= 0");
  Check(std::isfinite(p.range_max_m) && p.range_max_m > p.range_min_m, where, "range_max_m",
        p.range_max_m, "> range_min_m");
  Check(std::isfinite(p.noise_m) && p.noise_m >= 0, where, "noise_m", p.noise_m, ">= 0");
  Check(p.dropout >= 0 && p.dropout < 1, where, "dropout", p.dropout, "in [0, 1)");
  Check(p.layer.mark_range_m > 0, where, "mark_range_m", p.layer.mark_range_m, "> 0");
  Check(p.layer.clear_range_m > 0, where, "clear_range_m", p.layer.clear_range_m, "> 0");
  Check(p.replan_clearance_m > 0, where, "replan_clearance_m", p.replan_clearance_m, "> 0");
  Check(std::isfinite(p.replan_period_s) && p.replan_period_s >= 0, where, "replan_period_s",
        p.replan_period_s, ">= 0");
}

double RayCircle(Vec2 o, Vec2 u, Vec2 c, double r) {
  const Vec2 w = c - o;
  const double tc = w.x * u.x + w.y * u.y;
  const double d2 = w.x * w.x + w.y * w.y - tc * tc;
  if (tc < 0 || d2 > r * r) return kInf;
  return std::max(0.0, tc - std::sqrt(r * r - d2));
}

RangeSensor::RangeSensor(const RangeSensorParams& p, std::uint64_t seed)
    : p_(p), seed_(seed), rng_(seed) {
  const double step = p.fov_rad / p.beams;
  scan_.angle_min_rad = -0.5 * p.fov_rad + 0.5 * step;
  scan_.angle_increment_rad = step;
  scan_.range_min_m = p.range_min_m;
  scan_.range_max_m = p.range_max_m;
  scan_.ranges_m.assign(static_cast<std::size_t>(p.beams), kInf);
}

void RangeSensor::Reset() { rng_ = Rng(seed_); }

const LaserScan& RangeSensor::Scan(const Pose2& truth, const std::vector<Obstacle>& circles,
                                   const MapLayer* map) {
  std::vector<double>& r = scan_.ranges_m;
  std::fill(r.begin(), r.end(), kInf);
  const Vec2 o = truth.Position();
  const int n = p_.beams;
  const double step = scan_.angle_increment_rad;
  for (const Obstacle& c : circles) {
    const double radius = std::max(c.radius_m, kPostRadiusM);
    const Vec2 w = c.position_m - o;
    const double d = w.Norm();
    if (d <= radius || d - radius > p_.range_max_m) continue;
    // The beams within the angle the circle subtends (around the heading, wrapped).
    const double bearing = AngleDiff(std::atan2(w.y, w.x), truth.psi_rad);
    const double half = std::asin(radius / d);
    const int lo = static_cast<int>(std::floor((bearing - half - scan_.angle_min_rad) / step));
    const int hi = static_cast<int>(std::ceil((bearing + half - scan_.angle_min_rad) / step));
    for (int k = lo; k <= hi; ++k) {
      int i = k % n;
      if (i < 0) i += n;
      if (p_.fov_rad < kTwoPi - 1e-9 && (k < 0 || k >= n)) continue;  // outside the field of view
      const double a = truth.psi_rad + scan_.AngleOf(static_cast<std::size_t>(i));
      const double t = RayCircle(o, {std::cos(a), std::sin(a)}, c.position_m, radius);
      r[static_cast<std::size_t>(i)] = std::min(r[static_cast<std::size_t>(i)], t);
    }
  }
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (map != nullptr) {
      const double a = truth.psi_rad + scan_.AngleOf(i);
      const double reach = std::min(r[i], p_.range_max_m);
      r[i] = std::min(r[i], RayMap(map->distance, o, {std::cos(a), std::sin(a)}, reach));
    }
    if (p_.dropout > 0 && rng_.Uniform() < p_.dropout) {
      r[i] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (!std::isfinite(r[i])) continue;
    if (p_.noise_m > 0) r[i] += rng_.Normal(0.0, p_.noise_m);
    if (r[i] < p_.range_min_m || r[i] > p_.range_max_m) r[i] = kInf;
  }
  return scan_;
}

}  // namespace ugv
