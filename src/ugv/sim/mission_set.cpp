#include "ugv/sim/mission_set.h"

#include <fmt/format.h>

#include <charconv>
#include <filesystem>

#include "ugv/core/error.h"
#include "ugv/sim/random_obstacles.h"
#include "ugv/sim/unmapped_obstacles.h"

namespace ugv {
namespace {

std::vector<std::string> SplitColons(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == ':') {
      parts.push_back(s.substr(begin, i - begin));
      begin = i + 1;
    }
  return parts;
}

// A whole-string unsigned integer, or InputError naming the set and the argument.
std::uint64_t ParseUnsigned(const std::string& text, const char* set, const char* what) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw InputError(
        fmt::format("mission set {}: {} '{}' is not a non-negative integer", set, what, text));
  return v;
}

std::vector<Mission> AnyHeadingFromArgs(const std::vector<std::string>& args) {
  if (!args.empty()) throw InputError("mission set any-heading takes no arguments");
  return AnyHeadingMissions();
}

std::vector<Mission> RandomObstaclesFromArgs(const std::vector<std::string>& args) {
  if (args.size() > 2)
    throw InputError(
        "mission set random-obstacles: at most COUNT and SEED (random-obstacles:COUNT:SEED)");
  const std::uint64_t count =
      args.empty() ? 20 : ParseUnsigned(args[0], "random-obstacles", "COUNT");
  const std::uint64_t seed =
      args.size() < 2 ? 1 : ParseUnsigned(args[1], "random-obstacles", "SEED");
  if (count < 1 || count > static_cast<std::uint64_t>(kMaxRandomMissions))
    throw InputError(fmt::format("mission set random-obstacles: COUNT = {} must be in [1, {}]",
                                 count, kMaxRandomMissions));
  return RandomObstacleMissions(static_cast<int>(count), seed);
}

std::vector<Mission> UnmappedFromArgs(const std::vector<std::string>& args) {
  if (args.size() > 2)
    throw InputError("mission set unmapped: at most COUNT and SEED (unmapped:COUNT:SEED)");
  const std::uint64_t count = args.empty() ? 200 : ParseUnsigned(args[0], "unmapped", "COUNT");
  const std::uint64_t seed = args.size() < 2 ? 1 : ParseUnsigned(args[1], "unmapped", "SEED");
  if (count < 1 || count > static_cast<std::uint64_t>(kMaxRandomMissions))
    throw InputError(fmt::format("mission set unmapped: COUNT = {} must be in [1, {}]", count,
                                 kMaxRandomMissions));
  return UnmappedMissions(static_cast<int>(count), seed);
}

std::vector<Mission> UTrapFromArgs(const std::vector<std::string>& args) {
  if (!args.empty()) throw InputError("mission set u-trap takes no arguments");
  return UTrapMissions();
}

std::vector<Mission> MazeFromArgs(const std::vector<std::string>& args) {
  if (!args.empty()) throw InputError("mission set maze takes no arguments");
  return MazeMissions();
}

std::vector<Mission> CorridorFromArgs(const std::vector<std::string>& args) {
  if (!args.empty()) throw InputError("mission set corridor takes no arguments");
  return CorridorMissions();
}

std::string Head(const std::string& spec) { return spec.substr(0, spec.find(':')); }

}  // namespace

std::vector<MissionSetEntry> MissionSets() {
  return {
      {"any-heading", "any-heading",
       "16 obstacle-free missions: start heading 0, +-90, 180 deg x a goal in each quadrant",
       AnyHeadingFromArgs},
      {"random-obstacles", "random-obstacles[:COUNT[:SEED]]",
       "COUNT (20) seeded random obstacle fields with a guaranteed free path (seed 1)",
       RandomObstaclesFromArgs},
      {"unmapped", "unmapped[:COUNT[:SEED]]",
       "COUNT (200) random fields, each with 3 obstacles on no map that only the range sensor "
       "sees (seed 1)",
       UnmappedFromArgs},
      {"u-trap", "u-trap", "a U of obstacles between start and goal (planner: grid)",
       UTrapFromArgs},
      {"maze", "maze", "the bundled maze map data/maps/maze.yaml (planner: grid)", MazeFromArgs},
      {"corridor", "corridor",
       "an L-shaped corridor 1.2 m wide (data/maps/corridor.yaml) with obstacles in it",
       CorridorFromArgs}};
}

bool IsMissionSet(const std::string& spec) {
  if (spec.find(',') != std::string::npos) return true;
  const std::string head = Head(spec);
  for (const MissionSetEntry& e : MissionSets())
    if (e.name == head) return true;
  return false;
}

std::vector<Mission> ResolveMissionSet(const std::string& spec) {
  // A comma-separated list: the missions of each spec in turn.
  if (spec.find(',') != std::string::npos && !std::filesystem::exists(spec)) {
    std::vector<Mission> out;
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = spec.find(',', start);
      std::string part =
          spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      const std::size_t b = part.find_first_not_of(' '), e = part.find_last_not_of(' ');
      part = b == std::string::npos ? std::string() : part.substr(b, e - b + 1);
      if (part.empty()) throw InputError(fmt::format("mission list '{}': an empty entry", spec));
      for (Mission& m : ResolveMissionSet(part)) out.push_back(std::move(m));
      if (comma == std::string::npos) return out;
      start = comma + 1;
    }
  }
  if (!std::filesystem::exists(spec)) {
    const std::vector<std::string> parts = SplitColons(spec);
    for (const MissionSetEntry& e : MissionSets())
      if (e.name == parts.front())
        return e.make(std::vector<std::string>(parts.begin() + 1, parts.end()));
    bool builtin = false;
    for (const std::string& n : BuiltinMissionNames()) builtin = builtin || n == spec;
    if (!builtin) {
      std::string known;
      for (const std::string& n : BuiltinMissionNames()) known += (known.empty() ? "" : ", ") + n;
      std::string sets;
      for (const MissionSetEntry& e : MissionSets()) sets += (sets.empty() ? "" : ", ") + e.syntax;
      throw InputError(
          fmt::format("unknown mission '{}' (built-in: {}; sets: {}; or give a .yaml file)", spec,
                      known, sets));
    }
  }
  return {ResolveMission(spec)};
}

std::vector<Mission> AnyHeadingMissions() {
  const double headings_deg[] = {0.0, 90.0, 180.0, -90.0};
  const Vec2 goals[] = {{1.6, 0.9}, {-0.85, 0.85}, {-0.85, -1.8}, {0.95, -1.15}};
  std::vector<Mission> out;
  for (double h : headings_deg)
    for (const Vec2& g : goals) {
      Mission m;
      m.name = fmt::format("any-heading_psi{:+04.0f}_goal{:+.1f}{:+.1f}", h, g.x, g.y);
      m.start = {0.0, 0.0, h * kPi / 180.0};
      m.goal_m = g;
      m.timeout_s = 60.0;
      ValidateMission(m, m.name);
      out.push_back(m);
    }
  return out;
}

std::vector<Mission> UTrapMissions() {
  Mission m;
  m.name = "u-trap";
  m.goal_m = {6.0, 0.0};
  m.timeout_s = 150.0;
  m.navigation.planner = "grid";
  for (int k = 0; k <= 6; ++k) m.obstacles.push_back({{3.5, -1.2 + 0.4 * k}, 0.25});
  for (int k = 0; k < 4; ++k) {
    m.obstacles.push_back({{2.0 + 0.4 * k, 1.2}, 0.25});
    m.obstacles.push_back({{2.0 + 0.4 * k, -1.2}, 0.25});
  }
  ValidateMission(m, m.name);
  PrepareNavigation(m);
  return {m};
}

std::string MazeMapPath() { return std::string(UGV_SOURCE_DIR) + "/data/maps/maze.yaml"; }

std::vector<Mission> MazeMissions() {
  Mission m;
  m.name = "maze";
  m.start = {0.0, 0.0, kPi / 2};
  m.goal_m = {6.0, 0.0};
  m.timeout_s = 300.0;
  m.navigation.planner = "grid";
  m.navigation.map = MazeMapPath();
  m.map = LoadMapLayer(MazeMapPath());
  ValidateMission(m, m.name);
  PrepareNavigation(m);
  return {m};
}

std::string CorridorMapPath() { return std::string(UGV_SOURCE_DIR) + "/data/maps/corridor.yaml"; }

std::vector<Mission> CorridorMissions() {
  Mission m;
  m.name = "corridor";
  m.goal_m = {9.0, 6.0};
  m.timeout_s = 240.0;
  m.navigation.map = CorridorMapPath();
  m.map = LoadMapLayer(CorridorMapPath());
  // Alternately on either side of the corridor's centre line, 0.3 m off it.
  m.obstacles = {{{2.5, 0.3}, 0.12}, {{4.5, -0.3}, 0.12}, {{6.5, 0.3}, 0.12},
                 {{9.3, 1.8}, 0.12}, {{8.7, 3.6}, 0.12},  {{9.3, 5.0}, 0.12}};
  ValidateMission(m, m.name);
  PrepareNavigation(m);
  return {m};
}

}  // namespace ugv
