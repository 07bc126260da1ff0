#include "ugv/sim/unmapped_obstacles.h"

#include <fmt/format.h>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/guidance/path_follower.h"
#include "ugv/sim/random_obstacles.h"
#include "ugv/sim/recording.h"

namespace ugv {
namespace {

double Gap(const Obstacle& a, const Obstacle& b) {
  return (a.position_m - b.position_m).Norm() - a.radius_m - b.radius_m;
}

// One circle on the first path, or false when no draw passes the margins.
bool DrawCircle(const Mission& m, const Path& first, const UnmappedFieldParams& p, Rng& rng,
                Obstacle* out) {
  for (int draw = 0; draw < kMaxDrawsPerObstacle; ++draw) {
    const Vec2 on = PointAt(first, rng.Uniform(0.2, 0.85) * first.length_m());
    const Obstacle c{
        on + Vec2{rng.Uniform(-p.lateral_m, p.lateral_m), rng.Uniform(-p.lateral_m, p.lateral_m)},
        rng.Uniform(p.min_radius_m, p.max_radius_m)};
    if ((c.position_m - m.start.Position()).Norm() - c.radius_m < p.start_margin_m) continue;
    if ((c.position_m - m.goal_m).Norm() - c.radius_m < m.apf.rho0_m + 0.1) continue;
    bool apart = true;
    for (const Obstacle& o : m.obstacles) apart = apart && Gap(c, o) >= p.spacing_m;
    for (const Obstacle& o : m.unmapped_obstacles) apart = apart && Gap(c, o) >= p.spacing_m;
    if (!apart) continue;
    *out = c;
    return true;
  }
  return false;
}

// A path exists with every circle known, with the clearance the header names.
bool PassableKnowingAll(const Mission& m, const UnmappedFieldParams& p) {
  Mission all = m;
  all.obstacles.insert(all.obstacles.end(), m.unmapped_obstacles.begin(),
                       m.unmapped_obstacles.end());
  all.unmapped_obstacles.clear();
  all.navigation.planner = "grid";
  const PlanResult plan = BuildNavigationWorld(all)->initial;
  return plan.found() && plan.min_clearance_m >= m.collision_radius_m + p.path_margin_m;
}

}  // namespace

Mission UnmappedField(std::uint64_t seed, int index, const UnmappedFieldParams& p) {
  UGV_DEMAND(p.count >= 0 && p.max_radius_m >= p.min_radius_m && p.min_radius_m >= 0);
  Mission base = RandomObstacleField(seed, index).mission;
  base.name = fmt::format("unmapped-{}-{}", seed, index);
  base.navigation.planner = "";
  const PlanResult first = BuildNavigationWorld(base)->initial;
  if (!first.found() || p.count == 0) return base;
  const Path path = MakePath(first.path);
  Rng rng(MixSeed(seed ^ kUnmappedSalt, static_cast<std::uint64_t>(index)));
  for (int attempt = 0; attempt < kMaxUnmappedDraws; ++attempt) {
    Mission m = base;
    bool drawn = true;
    for (int k = 0; drawn && k < p.count; ++k) {
      Obstacle c;
      drawn = DrawCircle(m, path, p, rng, &c);
      if (drawn) m.unmapped_obstacles.push_back(c);
    }
    if (!drawn || !PassableKnowingAll(m, p)) continue;
    // The detours need time: the timeout of the free path, plus 15 s per unmapped circle.
    m.timeout_s += 15.0 * p.count;
    ValidateMission(m, m.name);
    return m;
  }
  return base;
}

std::vector<Mission> UnmappedMissions(int count, std::uint64_t seed, const UnmappedFieldParams& p) {
  if (count < 1 || count > kMaxRandomMissions)
    throw InputError(
        fmt::format("unmapped: COUNT = {} must be in [1, {}]", count, kMaxRandomMissions));
  std::vector<Mission> out;
  out.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) out.push_back(UnmappedField(seed, i, p));
  return out;
}

}  // namespace ugv
