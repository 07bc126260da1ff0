#include "ugv/teleop/gamepad_map.h"

#include <fmt/format.h>
#include <libevdev/libevdev.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"

namespace ugv::teleop {
namespace {

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// An axis or button: an evdev code name of `type`, or a number (0..max).
int ParseCode(const YamlMap& m, const std::string& key, unsigned type) {
  const std::string text = m.String(key);
  const int max = type == EV_ABS ? ABS_MAX : KEY_MAX;
  const char* kind = type == EV_ABS ? "axis" : "button";
  int code = -1;
  if (!text.empty() && std::isdigit(static_cast<unsigned char>(text[0]))) {
    code = m.Integer(key);
  } else {
    code = libevdev_event_code_from_name(type, text.c_str());
    if (code < 0)
      throw InputError(fmt::format(
          "{} (line {}): '{}': '{}' is no evdev {} name (e.g. {})", m.where(), m.Line(key), key,
          text, kind, type == EV_ABS ? "ABS_X, ABS_Y, ABS_RX" : "BTN_START, BTN_EAST"));
  }
  if (code < 0 || code > max)
    throw InputError(fmt::format("{} (line {}): '{}': {} {} is out of 0..{}", m.where(),
                                 m.Line(key), key, kind, code, max));
  return code;
}

AxisMap ParseAxis(const YamlMap& parent, const std::string& key) {
  const YamlMap m = parent.Map(key);
  AxisMap a;
  a.code = ParseCode(m, "axis", EV_ABS);
  a.invert = m.Boolean("invert", false);
  m.RejectUnknownKeys();
  return a;
}

double Fraction(const YamlMap& m, const std::string& key, double fallback, double lo, double hi,
                bool lo_open) {
  const double v = m.Number(key, fallback);
  if (v > hi || v < lo || (lo_open && v == lo))
    throw InputError(fmt::format("{} (line {}): '{}': {} is out of {}{}..{}]", m.where(),
                                 m.Line(key), key, v, lo_open ? "(" : "[", lo, hi));
  return v;
}

void ParseButtons(const YamlMap& parent, GamepadMap& g) {
  const YamlMap m = parent.Map("buttons");
  const std::pair<const char*, int*> fields[] = {{"arm", &g.arm_button},
                                                 {"disarm", &g.disarm_button},
                                                 {"stop", &g.stop_button},
                                                 {"mode", &g.mode_button}};
  std::map<int, std::string> seen;
  for (const auto& [key, code] : fields) {
    if (std::string(key) == "mode" && !m.Has(key)) continue;  // the one optional button
    *code = ParseCode(m, key, EV_KEY);
    if (const auto it = seen.find(*code); it != seen.end())
      throw InputError(fmt::format("{} (line {}): '{}': the same button as '{}'", m.where(),
                                   m.Line(key), key, it->second));
    seen[*code] = key;
  }
  m.RejectUnknownKeys();
}

std::vector<DeviceMatch> ParseMatch(const YamlMap& m) {
  std::vector<DeviceMatch> out;
  if (!m.Has("match")) return out;
  const YAML::Node list = m.Raw("match");
  if (!list.IsSequence())
    throw InputError(
        fmt::format("{} (line {}): 'match': expected a list of {{vendor, product, "
                    "name}} rules",
                    m.where(), m.Line("match")));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YamlMap r(list[i], fmt::format("{}: match[{}]", m.where(), i));
    DeviceMatch d;
    if (r.Has("vendor")) d.vendor = r.Integer("vendor");
    if (r.Has("product")) d.product = r.Integer("product");
    d.name = r.String("name", "");
    r.RejectUnknownKeys();
    if (!d.vendor && !d.product && d.name.empty())
      throw InputError(fmt::format("{}: a rule needs vendor, product or name", r.where()));
    out.push_back(d);
  }
  return out;
}

}  // namespace

bool DeviceMatch::Matches(const DeviceIdentity& d) const {
  if (vendor && *vendor != d.vendor) return false;
  if (product && *product != d.product) return false;
  return name.empty() || Lower(d.name).find(Lower(name)) != std::string::npos;
}

const char* ToString(PadButton b) {
  switch (b) {
    case PadButton::kArm:
      return "arm";
    case PadButton::kDisarm:
      return "disarm";
    case PadButton::kMode:
      return "mode";
    case PadButton::kStop:
      return "stop";
  }
  return "?";
}

std::optional<PadButton> GamepadMap::ButtonFor(int code) const {
  if (code < 0) return std::nullopt;
  if (code == arm_button) return PadButton::kArm;
  if (code == disarm_button) return PadButton::kDisarm;
  if (code == stop_button) return PadButton::kStop;
  if (code == mode_button) return PadButton::kMode;
  return std::nullopt;
}

double ShapeAxis(double v, double dead_band, double expo, double limit) {
  if (!std::isfinite(v)) return 0.0;  // a broken reading never moves the robot
  const double a = std::min(1.0, std::abs(v));
  if (a <= dead_band) return 0.0;
  const double u = (a - dead_band) / (1.0 - dead_band);
  return std::copysign(limit * ((1.0 - expo) * u + expo * u * u * u), v);
}

Stick GamepadMap::Shape(double forward_raw, double turn_raw) const {
  const double f =
      ShapeAxis(forward.invert ? -forward_raw : forward_raw, dead_band, expo, speed_limit);
  const double t = ShapeAxis(turn.invert ? -turn_raw : turn_raw, dead_band, expo, turn_limit);
  return {static_cast<int>(std::lround(kStickMax * f)),
          static_cast<int>(std::lround(kStickMax * t))};
}

GamepadMap LoadGamepadMap(const std::string& path) {
  const YamlMap m(LoadYamlFile(path), path);
  GamepadMap g;
  g.file = path;
  g.name = m.String("name");
  g.match = ParseMatch(m);
  g.forward = ParseAxis(m, "forward");
  g.turn = ParseAxis(m, "turn");
  if (g.forward.code == g.turn.code)
    throw InputError(
        fmt::format("{} (line {}): 'turn': the same axis as 'forward'", path, m.Line("turn")));
  ParseButtons(m, g);
  g.dead_band = Fraction(m, "dead_band", g.dead_band, 0.0, 0.9, false);
  g.expo = Fraction(m, "expo", g.expo, 0.0, 1.0, false);
  g.speed_limit = Fraction(m, "speed_limit", g.speed_limit, 0.0, 1.0, true);
  g.turn_limit = Fraction(m, "turn_limit", g.turn_limit, 0.0, 1.0, true);
  m.RejectUnknownKeys();
  return g;
}

std::string BundledGamepadMapDir() { return std::string(UGV_SOURCE_DIR) + "/config/gamepads"; }

std::vector<GamepadMap> BundledGamepadMaps() {
  std::vector<GamepadMap> maps;
  for (const char* name : {"xbox", "dualshock", "generic"})
    maps.push_back(LoadGamepadMap(fmt::format("{}/{}.yaml", BundledGamepadMapDir(), name)));
  return maps;
}

GamepadMap ChooseGamepadMap(const DeviceIdentity& d) {
  std::vector<GamepadMap> maps = BundledGamepadMaps();
  for (GamepadMap& m : maps) {
    const bool fits =
        m.match.empty() || std::any_of(m.match.begin(), m.match.end(),
                                       [&](const DeviceMatch& r) { return r.Matches(d); });
    if (fits) return std::move(m);
  }
  return std::move(maps.back());
}

}  // namespace ugv::teleop
