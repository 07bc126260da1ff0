#include "ugv/sim/gnc_settings.h"

#include <fmt/format.h>

#include <sstream>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

ControllerSettings ReadNumbers(const YamlMap& parent, const std::string& key) {
  ControllerSettings out;
  if (!parent.Has(key)) return out;
  const YAML::Node node = parent.Raw(key);
  if (!node.IsMap())
    throw InputError(fmt::format("{} (line {}): '{}' must be a mapping of numbers", parent.where(),
                                 node.Mark().line + 1, key));
  const YamlMap m(node, parent.where() + ": " + key);
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    out[name] = m.Number(name);
  }
  return out;
}

std::string InlineMap(const ControllerSettings& s) {
  std::string out;
  for (const auto& [k, v] : s)
    out += fmt::format("{}{}: {}", out.empty() ? "" : ", ", k, FormatDouble(v));
  return "{" + out + "}";
}

}  // namespace

std::vector<std::string> ApfSettingNames() { return ApfParameterTable().table()->Names(); }

ApfParams WithApfSettings(ApfParams p, const ControllerSettings& apf, const std::string& where) {
  return ApfParameterTable().Configured(p, apf, where + ": apf");
}

ControllerSettings ApfSettings(const ApfParams& p) { return ApfParameterTable().Settings(p); }

GncSettings LoadGncSettings(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlMap y(root, path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(
        fmt::format("{}: unsupported settings version {} (expected 1)", path, version));
  GncSettings s;
  s.controller = y.String("controller");
  s.controller_settings = ReadNumbers(y, "controller_settings");
  s.apf = ReadNumbers(y, "apf");
  y.RejectUnknownKeys();
  // Checks, makes nothing. A sample time the file gives is checked against the
  // mission's where the settings meet a mission (ResolveController), not here.
  const auto ts = s.controller_settings.find("sample_time_s");
  ResolveController(s.controller, s.controller_settings,
                    ts != s.controller_settings.end() ? ts->second : 0.1, path);
  WithApfSettings(ApfParams{}, s.apf, path);
  return s;
}

std::string GncSettingsToYaml(const GncSettings& s, const std::string& comment) {
  std::string out;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out += "# " + line + "\n";
  out += "version: 1\n";
  out += fmt::format("controller: {}\n", s.controller);
  out += fmt::format("controller_settings: {}\n", InlineMap(s.controller_settings));
  out += fmt::format("apf: {}\n", InlineMap(s.apf));
  return out;
}

Mission ApplyGncSettings(Mission m, const GncSettings& s, const std::string& where) {
  m.apf = WithApfSettings(m.apf, s.apf, where);
  ControllerSettings& c = m.controller_settings[s.controller];
  for (const auto& [k, v] : s.controller_settings) c[k] = v;
  MissionController(m, s.controller, where);  // checks the merged settings
  return m;
}

GncConfig ResolveGnc(const Mission& m, const std::string& controller) {
  return {MissionController(m, controller), m.apf};
}

std::string ChooseController(const std::string& requested, bool given,
                             const std::optional<GncSettings>& settings,
                             const std::string& settings_source, const std::string& option) {
  if (!settings) return requested;
  if (!given) return settings->controller;
  if (requested != settings->controller)
    throw InputError(fmt::format("{} {}: {} is for controller '{}'", option, requested,
                                 settings_source, settings->controller));
  return requested;
}

}  // namespace ugv
