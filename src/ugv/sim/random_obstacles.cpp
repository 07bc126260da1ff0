#include "ugv/sim/random_obstacles.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sim/recording.h"

namespace ugv {
namespace {

double DistanceToSegment(Vec2 a, Vec2 b, Vec2 q) {
  const Vec2 ab = b - a, aq = q - a;
  const double len2 = ab.x * ab.x + ab.y * ab.y;
  const double t = len2 > 0 ? std::clamp((aq.x * ab.x + aq.y * ab.y) / len2, 0.0, 1.0) : 0.0;
  return (q - (a + t * ab)).Norm();
}

}  // namespace

double DistanceToPath(const std::array<Vec2, 3>& path, Vec2 q) {
  return std::min(DistanceToSegment(path[0], path[1], q), DistanceToSegment(path[1], path[2], q));
}

RandomField RandomObstacleField(std::uint64_t seed, int index, const RandomFieldParams& p) {
  UGV_DEMAND(p.min_obstacles >= 0 && p.max_obstacles >= p.min_obstacles);
  UGV_DEMAND(p.min_distance_m > 0 && p.max_distance_m >= p.min_distance_m);
  Rng rng(MixSeed(seed, static_cast<std::uint64_t>(index)));
  RandomField f;
  Mission& m = f.mission;
  m.name = fmt::format("random-obstacles-{}-{}", seed, index);
  UGV_DEMAND(p.free_path_clearance_m > m.collision_radius_m);
  m.start = {0.0, 0.0, rng.Uniform(-kPi, kPi)};
  const double distance = rng.Uniform(p.min_distance_m, p.max_distance_m);
  const double direction = rng.Uniform(-kPi, kPi);
  const Vec2 along{std::cos(direction), std::sin(direction)};
  const Vec2 side{-along.y, along.x};
  m.goal_m = distance * along;
  const Vec2 waypoint =
      0.5 * distance * along + rng.Uniform(-p.waypoint_offset, p.waypoint_offset) * distance * side;
  f.free_path = {m.start.Position(), waypoint, m.goal_m};

  const int count = rng.UniformInt(p.min_obstacles, p.max_obstacles);
  for (int k = 0; k < count; ++k) {
    for (int draw = 0; draw < kMaxDrawsPerObstacle; ++draw) {
      const Vec2 c = rng.Uniform(0.1, 0.9) * distance * along +
                     rng.Uniform(-p.lateral_spread_m, p.lateral_spread_m) * side;
      const double r = rng.Uniform(0.0, p.max_radius_m);
      if (DistanceToPath(f.free_path, c) - r < p.free_path_clearance_m) continue;
      if ((c - m.goal_m).Norm() - r < m.apf.rho0_m + p.goal_margin_m) continue;
      m.obstacles.push_back({c, r});
      break;
    }
  }
  double length = 0.0;
  for (int i = 0; i < 2; ++i) length += (f.free_path[i + 1] - f.free_path[i]).Norm();
  m.timeout_s = std::ceil(20.0 + 15.0 * length);
  ValidateMission(m, m.name);
  return f;
}

std::vector<Mission> RandomObstacleMissions(int count, std::uint64_t seed,
                                            const RandomFieldParams& p) {
  if (count < 1 || count > kMaxRandomMissions)
    throw InputError(
        fmt::format("random-obstacles: COUNT = {} must be in [1, {}]", count, kMaxRandomMissions));
  std::vector<Mission> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(RandomObstacleField(seed, i, p).mission);
  return out;
}

}  // namespace ugv
