#include "ugv/sim/mission_navigation.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"
#include "ugv/navigation/map_file.h"
#include "ugv/sim/mission.h"

namespace ugv {
namespace {

// One navigation setting: its mission-file key and the field it sets.
struct NumberField {
  const char* key;
  double NavigationParams::*top = nullptr;
  double GridPlannerParams::*grid = nullptr;
  double ProgressCheckerParams::*progress = nullptr;
  double RecoveryParams::*recovery = nullptr;
  double& Of(NavigationParams& p) const {
    if (top) return p.*top;
    if (grid) return p.grid.*grid;
    if (progress) return p.progress.*progress;
    return p.recovery.*recovery;
  }
};

const std::vector<NumberField>& NumberFields() {
  using N = NavigationParams;
  using G = GridPlannerParams;
  using P = ProgressCheckerParams;
  using R = RecoveryParams;
  static const std::vector<NumberField> fields = {
      {"resolution_m", &N::resolution_m},
      {"grid_margin_m", &N::grid_margin_m},
      {"inflation_margin_m", &N::inflation_margin_m},
      {"cost_scaling_factor", &N::cost_scaling_factor},
      {"lookahead_m", &N::lookahead_m},
      {"cost_weight", nullptr, &G::cost_weight},
      {"keep_clearance_m", nullptr, &G::keep_clearance_m},
      {"sample_spacing_m", nullptr, &G::sample_spacing_m},
      {"smoothing_weight", nullptr, &G::smoothing_weight},
      {"required_movement_radius_m", nullptr, nullptr, &P::required_movement_radius_m},
      {"movement_time_allowance_s", nullptr, nullptr, &P::movement_time_allowance_s},
      {"spin_angle_rad", nullptr, nullptr, nullptr, &R::spin_angle_rad},
      {"spin_pwm_us", nullptr, nullptr, nullptr, &R::spin_pwm_us},
      {"spin_timeout_s", nullptr, nullptr, nullptr, &R::spin_timeout_s},
      {"backup_distance_m", nullptr, nullptr, nullptr, &R::backup_distance_m},
      {"backup_pwm_us", nullptr, nullptr, nullptr, &R::backup_pwm_us},
      {"backup_timeout_s", nullptr, nullptr, nullptr, &R::backup_timeout_s},
      {"wait_s", nullptr, nullptr, nullptr, &R::wait_s}};
  return fields;
}

void Check(bool ok, const std::string& where, const char* key, double v, const char* range) {
  if (!ok) throw InputError(fmt::format("{}: {} = {} must be {}", where, key, v, range));
}

}  // namespace

const char* RecoveryName(RecoveryKind k) {
  switch (k) {
    case RecoveryKind::kNone:
      return "none";
    case RecoveryKind::kReplan:
      return "replan";
    case RecoveryKind::kSpin:
      return "spin";
    case RecoveryKind::kBackUp:
      return "back-up";
    case RecoveryKind::kWait:
      return "wait";
  }
  return "?";
}

std::vector<std::string> PlannerNames() { return {"grid", "none"}; }

void ValidateNavigationParams(const NavigationParams& p, const std::string& where) {
  if (!p.planner.empty() && p.planner != "grid" && p.planner != "none")
    throw InputError(fmt::format("{}: planner = '{}' is not one of grid, none", where, p.planner));
  if (!p.estimate.empty() && p.estimate != "odometry" && p.estimate != "ekf")
    throw InputError(
        fmt::format("{}: estimate = '{}' is not one of odometry, ekf", where, p.estimate));
  NavigationParams copy = p;
  for (const NumberField& f : NumberFields())
    Check(std::isfinite(f.Of(copy)) && f.Of(copy) >= 0, where, f.key, f.Of(copy), ">= 0");
  Check(p.resolution_m > 0, where, "resolution_m", p.resolution_m, "> 0");
  Check(p.lookahead_m > 0, where, "lookahead_m", p.lookahead_m, "> 0");
  Check(p.grid.sample_spacing_m > 0, where, "sample_spacing_m", p.grid.sample_spacing_m, "> 0");
  Check(p.grid.smoothing_weight > 0 && p.grid.smoothing_weight <= 0.5, where, "smoothing_weight",
        p.grid.smoothing_weight, "in (0, 0.5]");
  Check(p.progress.required_movement_radius_m > 0, where, "required_movement_radius_m",
        p.progress.required_movement_radius_m, "> 0");
  Check(p.progress.movement_time_allowance_s > 0, where, "movement_time_allowance_s",
        p.progress.movement_time_allowance_s, "> 0");
  Check(p.recovery.max_each >= 0, where, "max_recoveries_each", p.recovery.max_each, ">= 0");
  for (const double pwm : {p.recovery.spin_pwm_us, p.recovery.backup_pwm_us})
    Check(pwm > 0 && pwm <= 20000, where, "spin_pwm_us / backup_pwm_us", pwm, "in (0, 20000]");
  for (const double t : {p.recovery.spin_timeout_s, p.recovery.backup_timeout_s, p.recovery.wait_s,
                         p.recovery.spin_angle_rad, p.recovery.backup_distance_m})
    Check(t > 0, where, "a recovery duration, angle or distance", t, "> 0");
}

NavigationParams ReadNavigationParams(const YamlMap& y, NavigationParams p) {
  for (const NumberField& f : NumberFields()) f.Of(p) = y.Number(f.key, f.Of(p));
  p.grid.allow_unknown = y.Boolean("allow_unknown", p.grid.allow_unknown);
  p.grid.smooth = y.Boolean("smooth", p.grid.smooth);
  p.grid.smoothing_passes = y.Integer("smoothing_passes", p.grid.smoothing_passes);
  p.recovery.max_each = y.Integer("max_recoveries_each", p.recovery.max_each);
  p.estimate = y.String("estimate", p.estimate);
  y.RejectUnknownKeys();
  if (!p.estimate.empty() && p.estimate != "odometry" && p.estimate != "ekf")
    throw InputError(fmt::format("{} (line {}): estimate '{}' is not one of odometry, ekf",
                                 y.where(), y.Line("estimate"), p.estimate));
  if (p.grid.smoothing_passes < 0)
    throw InputError(
        fmt::format("{}: smoothing_passes = {} must be >= 0", y.where(), p.grid.smoothing_passes));
  return p;
}

std::string NavigationToYaml(const NavigationParams& p) {
  const NavigationParams d;
  NavigationParams a = p, b = d;
  std::string items;
  const auto add = [&](const std::string& kv) { items += (items.empty() ? "" : ", ") + kv; };
  for (const NumberField& f : NumberFields())
    if (f.Of(a) != f.Of(b)) add(fmt::format("{}: {}", f.key, FormatDouble(f.Of(a))));
  if (p.grid.allow_unknown != d.grid.allow_unknown)
    add(fmt::format("allow_unknown: {}", p.grid.allow_unknown));
  if (p.grid.smooth != d.grid.smooth) add(fmt::format("smooth: {}", p.grid.smooth));
  if (p.grid.smoothing_passes != d.grid.smoothing_passes)
    add(fmt::format("smoothing_passes: {}", p.grid.smoothing_passes));
  if (p.recovery.max_each != d.recovery.max_each)
    add(fmt::format("max_recoveries_each: {}", p.recovery.max_each));
  if (!p.estimate.empty()) add(fmt::format("estimate: {}", p.estimate));
  return items.empty() ? "" : "navigation: {" + items + "}\n";
}

std::shared_ptr<const MapLayer> LoadMapLayer(const std::string& yaml_path) {
  auto layer = std::make_shared<MapLayer>();
  layer->path = std::filesystem::absolute(yaml_path).lexically_normal().string();
  layer->distance = Inflate(LoadMapFile(yaml_path).grid, {0.0, 0.0, 0.0});
  return layer;
}

bool PlannerEnabled(const Mission& m) {
  return m.navigation.planner == "grid" ||
         (m.navigation.planner.empty() &&
          (m.map != nullptr || !m.obstacles.empty() || !m.unmapped_obstacles.empty()));
}

namespace {

OccupancyGrid PlanningGrid(const Mission& m) {
  if (m.map != nullptr) {
    OccupancyGrid g = m.map->distance.grid;
    RasteriseCircles(g, m.obstacles);
    return g;
  }
  const NavigationParams& p = m.navigation;
  Vec2 lo = m.start.Position(), hi = lo;
  const auto extend = [&](Vec2 c, double r) {
    lo = {std::min(lo.x, c.x - r), std::min(lo.y, c.y - r)};
    hi = {std::max(hi.x, c.x + r), std::max(hi.y, c.y + r)};
  };
  extend(m.goal_m, 0.0);
  for (const Obstacle& o : m.obstacles) extend(o.position_m, o.radius_m);
  // Unmapped obstacles are not in the grid, but the grid must cover where they will be seen.
  for (const Obstacle& o : m.unmapped_obstacles) extend(o.position_m, o.radius_m);
  lo = lo - Vec2{p.grid_margin_m, p.grid_margin_m};
  hi = hi + Vec2{p.grid_margin_m, p.grid_margin_m};
  const int w = static_cast<int>(std::ceil((hi.x - lo.x) / p.resolution_m));
  const int h = static_cast<int>(std::ceil((hi.y - lo.y) / p.resolution_m));
  if (static_cast<double>(w) * h > 1 << 26)
    throw InputError(fmt::format(
        "mission {}: a planning grid of {} x {} cells at resolution_m = {} is too large", m.name, w,
        h, p.resolution_m));
  OccupancyGrid g = MakeGrid(p.resolution_m, {lo.x, lo.y, 0.0}, w, h);
  RasteriseCircles(g, m.obstacles);
  return g;
}

}  // namespace

std::shared_ptr<const NavigationWorld> BuildNavigationWorld(const Mission& m) {
  const auto t0 = std::chrono::steady_clock::now();
  auto w = std::make_shared<NavigationWorld>();
  const InflationParams inflation{m.collision_radius_m, m.navigation.inflation_margin_m,
                                  m.navigation.cost_scaling_factor};
  w->costmap = Inflate(PlanningGrid(m), inflation);
  w->initial = PlanOnGrid(w->costmap, m.start.Position(), m.goal_m, m.navigation.grid);
  w->obstacles = m.obstacles;
  w->unmapped = m.unmapped_obstacles;
  w->start = m.start;
  w->goal = m.goal_m;
  w->collision_radius_m = m.collision_radius_m;
  w->params = m.navigation;
  w->map = m.map.get();
  w->build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return w;
}

bool NavigationWorldMatches(const NavigationWorld& w, const Mission& m) {
  const auto same = [](const Obstacle& a, const Obstacle& b) {
    return a.position_m.x == b.position_m.x && a.position_m.y == b.position_m.y &&
           a.radius_m == b.radius_m;
  };
  return w.map == m.map.get() && w.params == m.navigation &&
         w.collision_radius_m == m.collision_radius_m && w.start.x_m == m.start.x_m &&
         w.start.y_m == m.start.y_m && w.goal.x == m.goal_m.x && w.goal.y == m.goal_m.y &&
         std::equal(w.obstacles.begin(), w.obstacles.end(), m.obstacles.begin(), m.obstacles.end(),
                    same) &&
         std::equal(w.unmapped.begin(), w.unmapped.end(), m.unmapped_obstacles.begin(),
                    m.unmapped_obstacles.end(), same);
}

void PrepareNavigation(Mission& m) {
  if (!PlannerEnabled(m)) {
    m.world.reset();
    return;
  }
  if (m.world == nullptr || !NavigationWorldMatches(*m.world, m)) m.world = BuildNavigationWorld(m);
}

}  // namespace ugv
