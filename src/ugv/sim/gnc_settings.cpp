#include "ugv/sim/gnc_settings.h"

#include <fmt/format.h>

#include <array>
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
    throw InputError(fmt::format("{} (line {}): '{}' must be a mapping of numbers",
                                 parent.where(), node.Mark().line + 1, key));
  const YamlMap m(node, parent.where() + ": " + key);
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    out[name] = m.Number(name);
  }
  return out;
}

std::string InlineMap(const ControllerSettings& s) {
  std::string out;
  for (const auto& [k, v] : s) out += fmt::format("{}{}: {}", out.empty() ? "" : ", ", k, FormatDouble(v));
  return "{" + out + "}";
}

}  // namespace

std::vector<std::string> ApfSettingNames() {
  ApfParams p;
  std::vector<std::string> names;
  for (const auto& f : ApfSettingFields(p)) names.emplace_back(f.name);
  return names;
}

std::array<detail::SettingField, 8> ApfSettingFields(ApfParams& p) {
  return {{{"k_att", &p.k_att},
           {"d_m", &p.d_m},
           {"eta", &p.eta},
           {"rho0_m", &p.rho0_m},
           {"v_max_m_s", &p.v_max_m_s},
           {"theta_rad", &p.theta_rad},
           {"h", &p.h},
           {"min_distance_m", &p.min_distance_m}}};
}

ApfParams WithApfSettings(ApfParams p, const ControllerSettings& apf, const std::string& where) {
  const auto fields = ApfSettingFields(p);
  detail::ApplySettings(apf, fields.data(), fields.size(), where + ": apf");
  ValidateApfParams(p, (where + ": apf").c_str());
  return p;
}

ControllerSettings ApfSettings(const ApfParams& p) {
  ApfParams copy = p;
  const auto fields = ApfSettingFields(copy);
  return detail::ReadSettings(fields.data(), fields.size());
}

GncSettings LoadGncSettings(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  const YamlMap y(root, path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(fmt::format("{}: unsupported settings version {} (expected 1)", path, version));
  GncSettings s;
  s.controller = y.String("controller");
  s.controller_settings = ReadNumbers(y, "controller_settings");
  s.apf = ReadNumbers(y, "apf");
  y.RejectUnknownKeys();
  try {
    MakeController(s.controller, s.controller_settings);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", path, e.what()));
  }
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
  MakeController(s.controller, c, m.sample_time_s);  // checks the merged settings
  return m;
}

}  // namespace ugv
