#pragma once
// Following a global path with the APF (docs/navigation.md, "Following the path").
//
// The path is a polyline p_0 .. p_n (p_n the goal) with arc lengths s_i. Each step the
// robot at q is projected onto the path (the closest point, searched forward from the
// previous projection so that the carrot never runs back along a path that doubles
// back on itself), at arc length s_q; the carrot is the path point at
//   s_c = min(s_q + L, s_n),  L the lookahead distance.
// The APF attracts to the carrot, with the conic magnitude K d whatever the carrot's
// distance (the attracting point is moved along the direction to the carrot to at least
// d from q), so that the attraction does not weaken against the repulsion because the
// carrot is near; once the carrot is the goal the APF attracts to the real goal with its
// own law. The APF's repulsion stays the avoidance of what the map lacks.

#include <cstddef>
#include <vector>

#include "ugv/core/pose.h"

namespace ugv {

struct Path {
  std::vector<Vec2> points;   ///< p_0 .. p_n
  std::vector<double> arc_m;  ///< s_i, s_0 = 0
  double length_m() const { return arc_m.empty() ? 0.0 : arc_m.back(); }
};
Path MakePath(std::vector<Vec2> points);

struct PathProjection {
  std::size_t segment = 0;  ///< the projection lies on [p_segment, p_segment+1]
  double arc_m = 0.0;       ///< s_q
  double lateral_m = 0.0;   ///< |q - its projection|
};

/// The closest point to q on the segments from `from.segment` to the first segment
/// more than `window_m` of arc further on.
PathProjection Project(const Path& path, Vec2 q, const PathProjection& from, double window_m = 2.0);

/// The path point at arc length s (clamped to the path).
Vec2 PointAt(const Path& path, double arc_m, std::size_t hint = 0);

struct Carrot {
  Vec2 point;            ///< the carrot
  bool is_goal = false;  ///< the carrot is the path's end
  Vec2 apf_goal;         ///< the point the APF attracts to (see the header comment)
};

/// The carrot for a robot at q projected at `at`; `conic_distance_m` is the APF's d.
Carrot CarrotFor(const Path& path, Vec2 q, const PathProjection& at, double lookahead_m,
                 double conic_distance_m);

}  // namespace ugv
