#include "ugv/guidance/path_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"

namespace ugv {

Path MakePath(std::vector<Vec2> points) {
  UGV_DEMAND(!points.empty());
  Path p;
  p.points = std::move(points);
  p.arc_m.resize(p.points.size(), 0.0);
  for (std::size_t i = 1; i < p.points.size(); ++i)
    p.arc_m[i] = p.arc_m[i - 1] + (p.points[i] - p.points[i - 1]).Norm();
  return p;
}

PathProjection Project(const Path& path, Vec2 q, const PathProjection& from, double window_m) {
  PathProjection best = from;
  if (path.points.size() < 2) {
    best.segment = 0;
    best.arc_m = 0.0;
    best.lateral_m = (q - path.points.front()).Norm();
    return best;
  }
  double best_d2 = std::numeric_limits<double>::infinity();
  const double limit = path.arc_m[std::min(from.segment, path.points.size() - 2)] + window_m;
  for (std::size_t i = std::min(from.segment, path.points.size() - 2); i + 1 < path.points.size();
       ++i) {
    if (path.arc_m[i] > limit) break;
    const Vec2 a = path.points[i], ab = path.points[i + 1] - a, aq = q - a;
    const double len2 = ab.x * ab.x + ab.y * ab.y;
    const double t = len2 > 0 ? std::clamp((aq.x * ab.x + aq.y * ab.y) / len2, 0.0, 1.0) : 0.0;
    const Vec2 e = q - (a + t * ab);
    const double d2 = e.x * e.x + e.y * e.y;  // squared: one square root per projection
    if (d2 < best_d2) {
      best_d2 = d2;
      best.segment = i;
      best.arc_m = path.arc_m[i] + t * std::sqrt(len2);
    }
  }
  best.lateral_m = std::sqrt(best_d2);
  return best;
}

Vec2 PointAt(const Path& path, double arc_m, std::size_t hint) {
  if (arc_m <= 0.0) return path.points.front();
  if (arc_m >= path.length_m()) return path.points.back();
  std::size_t i = std::min(hint, path.points.size() - 2);
  while (i + 2 < path.points.size() && path.arc_m[i + 1] < arc_m) ++i;
  const double len = path.arc_m[i + 1] - path.arc_m[i];
  const double t = len > 0 ? (arc_m - path.arc_m[i]) / len : 0.0;
  return path.points[i] + t * (path.points[i + 1] - path.points[i]);
}

Carrot CarrotFor(const Path& path, Vec2 q, const PathProjection& at, double lookahead_m,
                 double conic_distance_m) {
  Carrot c;
  const double s = at.arc_m + lookahead_m;
  c.is_goal = s >= path.length_m();
  c.point = PointAt(path, s, at.segment);
  if (c.is_goal) {
    c.apf_goal = c.point;
    return c;
  }
  const Vec2 to = c.point - q;
  const double dist = to.Norm();
  c.apf_goal = dist > 1e-9 && dist < conic_distance_m
                   ? q + (conic_distance_m * 1.000001 / dist) * to
                   : c.point;
  return c;
}

}  // namespace ugv
