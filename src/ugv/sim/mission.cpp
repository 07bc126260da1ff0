#include "ugv/sim/mission.h"

#include <fmt/format.h>

#include <filesystem>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"
#include "ugv/sim/gnc_settings.h"

namespace ugv {
namespace {

Mission Base(const std::string& name, Vec2 goal, double timeout_s) {
  Mission m;
  m.name = name;
  m.goal_m = goal;
  m.timeout_s = timeout_s;
  return m;
}

ApfParams ReadApf(const YamlMap& y) {
  ApfParams p;
  const BoundParameterTable<ApfParams>& table = ApfParameterTable();
  std::vector<double> values = table.ValuesOf(p);
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i] = y.Number((*table.table())[i].name, values[i]);
  table.Set(p, values);
  y.RejectUnknownKeys();
  return p;
}

StuckParams ReadStuck(const YamlMap& y) {
  StuckParams p;
  p.window_s = y.Number("window_s", p.window_s);
  p.progress_m = y.Number("progress_m", p.progress_m);
  p.escape = y.Boolean("escape", p.escape);
  p.escape_duration_s = y.Number("escape_duration_s", p.escape_duration_s);
  p.max_escapes = y.Integer("max_escapes", p.max_escapes);
  p.dead_zone_us = y.Number("dead_zone_us", p.dead_zone_us);
  y.RejectUnknownKeys();
  return p;
}

// A list of circles `key:` ({x_m, y_m, radius_m}), empty when absent.
std::vector<Obstacle> ReadObstacles(const YamlMap& y, const char* key, const std::string& path) {
  std::vector<Obstacle> out;
  if (!y.Has(key)) return out;
  const YAML::Node list = y.Raw(key);
  if (!list.IsSequence() && !list.IsNull())
    throw InputError(
        fmt::format("{} (line {}): '{}' must be a list", path, list.Mark().line + 1, key));
  for (std::size_t i = 0; list.IsSequence() && i < list.size(); ++i) {
    const YamlMap o(list[i],
                    fmt::format("{}: {}[{}] (line {})", path, key, i, list[i].Mark().line + 1));
    out.push_back({{o.Number("x_m"), o.Number("y_m")}, o.Number("radius_m", 0.0)});
    o.RejectUnknownKeys();
  }
  return out;
}

RangeSensorParams ReadScanner(const YamlMap& y) {
  RangeSensorParams p;
  p.enabled = y.Boolean("enabled", p.enabled);
  p.beams = y.Integer("beams", p.beams);
  p.fov_rad = y.Number("fov_rad", p.fov_rad);
  p.range_min_m = y.Number("range_min_m", p.range_min_m);
  p.range_max_m = y.Number("range_max_m", p.range_max_m);
  p.noise_m = y.Number("noise_m", p.noise_m);
  p.dropout = y.Number("dropout", p.dropout);
  p.layer.mark_range_m = y.Number("mark_range_m", p.layer.mark_range_m);
  p.layer.clear_range_m = y.Number("clear_range_m", p.layer.clear_range_m);
  p.replan_clearance_m = y.Number("replan_clearance_m", p.replan_clearance_m);
  p.replan_period_s = y.Number("replan_period_s", p.replan_period_s);
  y.RejectUnknownKeys();
  return p;
}

std::string ScannerToYaml(const RangeSensorParams& p) {
  const RangeSensorParams d;
  if (p == d) return "";
  const auto f = [](double v) { return FormatDouble(v); };
  return fmt::format(
      "scanner: {{enabled: {}, beams: {}, fov_rad: {}, range_min_m: {}, range_max_m: {}, "
      "noise_m: {}, dropout: {}, mark_range_m: {}, clear_range_m: {}, replan_clearance_m: {}, "
      "replan_period_s: {}}}\n",
      p.enabled ? "true" : "false", p.beams, f(p.fov_rad), f(p.range_min_m), f(p.range_max_m),
      f(p.noise_m), f(p.dropout), f(p.layer.mark_range_m), f(p.layer.clear_range_m),
      f(p.replan_clearance_m), f(p.replan_period_s));
}

std::string ObstaclesToYaml(const char* key, const std::vector<Obstacle>& list) {
  const auto f = [](double v) { return FormatDouble(v); };
  if (list.empty()) return fmt::format("{}: []\n", key);
  std::string out = fmt::format("{}:\n", key);
  for (const Obstacle& o : list)
    out += fmt::format("  - {{x_m: {}, y_m: {}, radius_m: {}}}\n", f(o.position_m.x),
                       f(o.position_m.y), f(o.radius_m));
  return out;
}

// planner:, map: (relative to the mission file) and navigation:.
void ReadNavigation(const YamlMap& y, const std::string& path, Mission& m) {
  m.navigation.planner = y.String("planner", "");
  if (!m.navigation.planner.empty() && m.navigation.planner != "grid" &&
      m.navigation.planner != "none")
    throw InputError(fmt::format("{} (line {}): planner '{}' is not one of grid, none", path,
                                 y.Raw("planner").Mark().line + 1, m.navigation.planner));
  if (y.Has("navigation")) m.navigation = ReadNavigationParams(y.Map("navigation"), m.navigation);
  if (y.Has("map")) {
    m.navigation.map = y.String("map");
    std::filesystem::path map_path(m.navigation.map);
    if (map_path.is_relative()) map_path = std::filesystem::path(path).parent_path() / map_path;
    try {
      m.map = LoadMapLayer(map_path.string());
      m.navigation.map = m.map->path;
    } catch (const InputError& e) {
      throw InputError(
          fmt::format("{} (line {}): map: {}", path, y.Raw("map").Mark().line + 1, e.what()));
    }
  }
}

}  // namespace

void ValidateMission(const Mission& m, const std::string& where) {
  auto bad = [&](const std::string& what) { throw InputError(fmt::format("{}: {}", where, what)); };
  if (!(m.goal_tolerance_m > 0))
    bad(fmt::format("goal_tolerance_m = {} must be > 0", m.goal_tolerance_m));
  if (!(m.timeout_s > 0)) bad(fmt::format("timeout_s = {} must be > 0", m.timeout_s));
  if (!(m.sample_time_s > 0 && m.sample_time_s <= 10))
    bad(fmt::format("sample_time_s = {} must be in (0, 10]", m.sample_time_s));
  if (!(m.collision_radius_m >= 0))
    bad(fmt::format("collision_radius_m = {} must be >= 0", m.collision_radius_m));
  if (m.obstacles.size() > kMaxMissionObstacles)
    bad(fmt::format("{} obstacles: at most {} are supported", m.obstacles.size(),
                    kMaxMissionObstacles));
  if (!(m.timeout_s / m.sample_time_s <= kMaxMissionSteps))
    bad(fmt::format(
        "timeout_s = {} at sample_time_s = {} is {:.3g} steps: at most {:.0f} are supported",
        m.timeout_s, m.sample_time_s, m.timeout_s / m.sample_time_s, kMaxMissionSteps));
  for (std::size_t i = 0; i < m.obstacles.size(); ++i)
    if (!(m.obstacles[i].radius_m >= 0))
      bad(fmt::format("obstacles[{}]: radius_m must be >= 0", i));
  if (m.unmapped_obstacles.size() > kMaxMissionObstacles)
    bad(fmt::format("{} unmapped obstacles: at most {} are supported", m.unmapped_obstacles.size(),
                    kMaxMissionObstacles));
  for (std::size_t i = 0; i < m.unmapped_obstacles.size(); ++i)
    if (!(m.unmapped_obstacles[i].radius_m >= 0))
      bad(fmt::format("unmapped_obstacles[{}]: radius_m must be >= 0", i));
  ValidateRangeSensorParams(m.scanner, where);
  const std::string apf_where = where + ": apf";
  ValidateApfParams(m.apf, apf_where.c_str());
  const std::string stuck_where = where + ": stuck";
  ValidateStuckParams(m.stuck, stuck_where.c_str());
  for (const auto& [name, settings] : m.controller_settings)
    ResolveController(name, settings, m.sample_time_s, where + ": controllers");
  ValidateNavigationParams(m.navigation, where + ": navigation");

  // Missions that cannot succeed are refused before they run.
  std::size_t i = 0;
  const double start_clearance = ObstacleClearance(m, m.start.Position(), &i);
  if (start_clearance < m.collision_radius_m)
    bad(fmt::format(
        "the start ({}, {}) is in collision with {}: {:.3f} m from its "
        "surface, closer than collision_radius_m = {}",
        m.start.x_m, m.start.y_m, ObstacleLabel(m, i), start_clearance, m.collision_radius_m));
  // Every point within the goal tolerance collides with one obstacle.
  const double goal_clearance = ObstacleClearance(m, m.goal_m, &i);
  if (goal_clearance + m.goal_tolerance_m < m.collision_radius_m)
    bad(
        fmt::format("the goal ({}, {}) is inside {}: {:.3f} m from its surface, so no "
                    "point within goal_tolerance_m = {} of it is farther than "
                    "collision_radius_m = {}",
                    m.goal_m.x, m.goal_m.y, ObstacleLabel(m, i), goal_clearance, m.goal_tolerance_m,
                    m.collision_radius_m));
  const double distance = (m.goal_m - m.start.Position()).Norm() - m.goal_tolerance_m;
  if (distance > m.apf.v_max_m_s * m.timeout_s)
    bad(fmt::format(
        "the goal is {:.3f} m from the start: at apf.v_max_m_s = {} m/s the mission "
        "needs at least {:.1f} s, more than timeout_s = {}",
        distance + m.goal_tolerance_m, m.apf.v_max_m_s, distance / m.apf.v_max_m_s, m.timeout_s));
}

double ObstacleClearance(const Mission& m, Vec2 p, std::size_t* index, bool unmapped) {
  double c = std::numeric_limits<double>::infinity();
  const auto nearest = [&](const std::vector<Obstacle>& list, std::size_t offset) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      const double d = (p - list[i].position_m).Norm() - list[i].radius_m;
      if (d < c) {
        c = d;
        if (index != nullptr) *index = offset + i;
      }
    }
  };
  nearest(m.obstacles, 0);
  if (unmapped) nearest(m.unmapped_obstacles, m.obstacles.size());
  if (m.map != nullptr) {
    const double d = m.map->distance.DistanceAt(p);
    if (d < c) {
      c = d;
      if (index != nullptr) *index = m.obstacles.size() + m.unmapped_obstacles.size();
    }
  }
  return c;
}

std::string ObstacleLabel(const Mission& m, std::size_t index) {
  if (index < m.obstacles.size()) return fmt::format("obstacles[{}]", index);
  if (index < m.obstacles.size() + m.unmapped_obstacles.size())
    return fmt::format("unmapped_obstacles[{}]", index - m.obstacles.size());
  return "the map";
}

bool ScannerActive(const Mission& m) { return m.scanner.enabled || !m.unmapped_obstacles.empty(); }

std::vector<std::string> MissionWarnings(const Mission& m) {
  std::vector<std::string> out;
  std::size_t i = 0;
  const double goal_clearance = ObstacleClearance(m, m.goal_m, &i);
  if (goal_clearance < m.collision_radius_m)
    out.push_back(
        fmt::format("the goal is {:.3f} m from the surface of {}, closer than collision_radius_m "
                    "= {}: only part of the goal tolerance can be reached",
                    goal_clearance, ObstacleLabel(m, i), m.collision_radius_m));
  else if (goal_clearance < m.apf.rho0_m)
    out.push_back(fmt::format(
        "the goal is {:.3f} m from the surface of {}, inside the APF influence "
        "distance apf.rho0_m = {}: the repulsion opposes the attraction there and the robot may "
        "stop short of the goal",
        goal_clearance, ObstacleLabel(m, i), m.apf.rho0_m));
  return out;
}

std::vector<std::string> BuiltinMissionNames() { return {"obstacle-free", "obstacles", "real"}; }

Mission BuiltinMission(const std::string& name) {
  // docs/simulation.md / thesis §4.3.1, §4.3.2, §5.2. All start at q0 = (0, 0, 0).
  if (name == "obstacle-free") return Base(name, {1.0, 0.0}, 30.0);
  if (name == "obstacles") {
    Mission m = Base(name, {6.0, 3.0}, 120.0);
    m.obstacles = {{{2.0, 3.5}, 0.0}, {{3.0, 1.0}, 0.0}, {{4.0, 2.5}, 0.0}, {{5.0, 3.0}, 0.0}};
    PrepareNavigation(m);  // the planner runs by default: its costmap, built once
    return m;
  }
  if (name == "real") return Base(name, {1.0, -1.0}, 40.0);
  std::string known;
  for (const auto& n : BuiltinMissionNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError(
      fmt::format("unknown mission '{}' (built-in: {}; or give a .yaml file)", name, known));
}

Mission LoadMission(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlMap y(root, path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(fmt::format("{}: unsupported mission version {} (expected 1)", path, version));
  Mission m;
  m.name = y.String("name", std::filesystem::path(path).stem().string());
  {
    const YamlMap s = y.Map("start");
    m.start = {s.Number("x_m"), s.Number("y_m"), s.Number("psi_rad", 0.0)};
    s.RejectUnknownKeys();
  }
  {
    const YamlMap g = y.Map("goal");
    m.goal_m = {g.Number("x_m"), g.Number("y_m")};
    g.RejectUnknownKeys();
  }
  m.obstacles = ReadObstacles(y, "obstacles", path);
  m.unmapped_obstacles = ReadObstacles(y, "unmapped_obstacles", path);
  if (y.Has("scanner")) m.scanner = ReadScanner(y.Map("scanner"));
  m.goal_tolerance_m = y.Number("goal_tolerance_m", m.goal_tolerance_m);
  m.timeout_s = y.Number("timeout_s", m.timeout_s);
  m.sample_time_s = y.Number("sample_time_s", m.sample_time_s);
  m.collision_radius_m = y.Number("collision_radius_m", m.collision_radius_m);
  ReadNavigation(y, path, m);
  if (y.Has("apf")) m.apf = ReadApf(y.Map("apf"));
  if (y.Has("stuck")) m.stuck = ReadStuck(y.Map("stuck"));
  if (y.Has("controllers")) {
    const YAML::Node c = y.Raw("controllers");
    if (!c.IsMap())
      throw InputError(
          fmt::format("{} (line {}): 'controllers' must be a mapping", path, c.Mark().line + 1));
    for (const auto& kv : c) {
      const std::string cname = kv.first.as<std::string>();
      const YamlMap cm(kv.second, fmt::format("{}: controllers: {}", path, cname));
      ControllerSettings settings;
      for (const auto& entry : kv.second) {
        const std::string key = entry.first.as<std::string>();
        settings[key] = cm.Number(key);
      }
      m.controller_settings[cname] = settings;
    }
  }
  y.RejectUnknownKeys();
  ValidateMission(m, path);
  PrepareNavigation(m);
  return m;
}

Mission ResolveMission(const std::string& name_or_path) {
  for (const auto& n : BuiltinMissionNames())
    if (n == name_or_path) return BuiltinMission(n);
  if (!std::filesystem::exists(name_or_path))
    BuiltinMission(name_or_path);  // throws, naming the built-ins
  return LoadMission(name_or_path);
}

ControllerConfig MissionController(const Mission& m, const std::string& controller,
                                   const std::string& where) {
  const auto it = m.controller_settings.find(controller);
  return ResolveController(controller,
                           it != m.controller_settings.end() ? it->second : ControllerSettings{},
                           m.sample_time_s, where);
}

std::string MissionToYaml(const Mission& m) {
  const auto f = [](double v) { return FormatDouble(v); };
  std::string out = "version: 1\n";
  out += fmt::format("name: {}\n", m.name);
  out += fmt::format("start: {{x_m: {}, y_m: {}, psi_rad: {}}}\n", f(m.start.x_m), f(m.start.y_m),
                     f(m.start.psi_rad));
  out += fmt::format("goal: {{x_m: {}, y_m: {}}}\n", f(m.goal_m.x), f(m.goal_m.y));
  out += ObstaclesToYaml("obstacles", m.obstacles);
  if (!m.unmapped_obstacles.empty())
    out += ObstaclesToYaml("unmapped_obstacles", m.unmapped_obstacles);
  out += fmt::format(
      "goal_tolerance_m: {}\ntimeout_s: {}\nsample_time_s: {}\ncollision_radius_m: {}\n",
      f(m.goal_tolerance_m), f(m.timeout_s), f(m.sample_time_s), f(m.collision_radius_m));
  const ApfParams& a = m.apf;
  out += fmt::format(
      "apf: {{k_att: {}, d_m: {}, eta: {}, rho0_m: {}, v_max_m_s: {}, theta_rad: {}, h: {}, "
      "min_distance_m: {}}}\n",
      f(a.k_att), f(a.d_m), f(a.eta), f(a.rho0_m), f(a.v_max_m_s), f(a.theta_rad), f(a.h),
      f(a.min_distance_m));
  const StuckParams& s = m.stuck;
  out += fmt::format(
      "stuck: {{window_s: {}, progress_m: {}, escape: {}, escape_duration_s: {}, max_escapes: "
      "{}{}}}\n",
      f(s.window_s), f(s.progress_m), s.escape ? "true" : "false", f(s.escape_duration_s),
      s.max_escapes,
      s.dead_zone_us >= 0 ? fmt::format(", dead_zone_us: {}", f(s.dead_zone_us)) : std::string());
  if (!m.navigation.planner.empty()) out += fmt::format("planner: {}\n", m.navigation.planner);
  if (m.map != nullptr) out += fmt::format("map: {}\n", m.map->path);
  out += NavigationToYaml(m.navigation);
  out += ScannerToYaml(m.scanner);
  if (!m.controller_settings.empty()) {
    out += "controllers:\n";
    for (const auto& [name, settings] : m.controller_settings) {
      out += fmt::format("  {}:\n", name);
      for (const auto& [k, v] : settings) out += fmt::format("    {}: {}\n", k, f(v));
    }
  }
  return out;
}

}  // namespace ugv
