#include "ugv/core/yaml_io.h"

#include <fmt/format.h>
#include <yaml-cpp/depthguard.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/text.h"

namespace ugv {
namespace {

// yaml-cpp keeps both entries of a repeated key and lookups see the first, so a
// second `goal:` would be silently ignored: refuse it, naming both lines.
// Non-scalar keys are refused too.
void RejectDuplicateKeys(const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) {
    for (const auto& item : node) RejectDuplicateKeys(item, path);
    return;
  }
  if (!node.IsMap()) return;
  std::map<std::string, int> first_line;
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    // Keys are names: a list or mapping as a key is a mistake (and readers take keys as text).
    if (!kv.first.IsScalar())
      throw InputError(
          fmt::format("{}:{}: a key must be a plain name, not a list or mapping", path, line));
    const auto [it, inserted] = first_line.emplace(kv.first.Scalar(), line);
    if (!inserted)
      throw InputError(fmt::format("{}:{}: duplicate key '{}' (first given at line {})", path, line,
                                   Excerpt(kv.first.Scalar()), it->second));
    RejectDuplicateKeys(kv.second, path);
  }
}

}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  const std::optional<std::string> text = ReadInputFile(path, kMaxYamlFileBytes, "a YAML file");
  if (!text) throw InputError(fmt::format("{}: cannot open file", path));
  try {
    YAML::Node node = YAML::Load(*text);
    if (!node.IsDefined() || node.IsNull())
      throw InputError(fmt::format("{}: empty YAML file", path));
    RejectDuplicateKeys(node, path);
    return node;
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own bound on its recursion; its message says only "bad file".
    throw InputError(
        fmt::format("{}:{}: lists and mappings nest too deeply (the parser stops at depth {})",
                    path, e.mark.line + 1, e.depth()));
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: YAML syntax error: {}", path, e.mark.line + 1, e.msg));
  }
}

YamlMap::YamlMap(YAML::Node node, std::string where)
    : node_(std::move(node)), where_(std::move(where)) {
  if (!node_.IsMap()) throw InputError(fmt::format("{}: expected a mapping", where_));
}

int YamlMap::Line(const std::string& key) const {
  const YAML::Node n = node_[key];
  return (n.IsDefined() ? n.Mark() : node_.Mark()).line + 1;
}

std::string YamlMap::At(const std::string& key) const {
  return fmt::format("{} (line {}): '{}'", where_, Line(key), key);
}

bool YamlMap::Has(const std::string& key) const { return node_[key].IsDefined(); }

YAML::Node YamlMap::Lookup(const std::string& key) const {
  used_.insert(key);
  YAML::Node n = node_[key];
  if (!n.IsDefined()) throw InputError(fmt::format("{}: missing key '{}'", where_, key));
  return n;
}

double YamlMap::Number(const std::string& key) const {
  YAML::Node n = Lookup(key);
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
    throw InputError(fmt::format("{}: expected a number, got '{}'", At(key),
                                 n.IsScalar() ? Excerpt(n.Scalar()) : "non-scalar"));
  if (!std::isfinite(v)) throw InputError(fmt::format("{}: value must be finite", At(key)));
  return v;
}
double YamlMap::Number(const std::string& key, double fallback) const {
  used_.insert(key);
  return Has(key) ? Number(key) : fallback;
}
int YamlMap::Integer(const std::string& key) const {
  YAML::Node n = Lookup(key);
  int v = 0;
  if (!n.IsScalar() || !YAML::convert<int>::decode(n, v))
    throw InputError(fmt::format("{}: expected an integer, got '{}'", At(key),
                                 n.IsScalar() ? Excerpt(n.Scalar()) : "non-scalar"));
  return v;
}
int YamlMap::Integer(const std::string& key, int fallback) const {
  used_.insert(key);
  return Has(key) ? Integer(key) : fallback;
}
bool YamlMap::Boolean(const std::string& key, bool fallback) const {
  used_.insert(key);
  if (!Has(key)) return fallback;
  YAML::Node n = Lookup(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
    throw InputError(fmt::format("{}: expected true or false", At(key)));
  return v;
}
std::string YamlMap::String(const std::string& key) const {
  YAML::Node n = Lookup(key);
  if (!n.IsScalar()) throw InputError(fmt::format("{}: expected a string", At(key)));
  return n.Scalar();
}
std::string YamlMap::String(const std::string& key, const std::string& fallback) const {
  used_.insert(key);
  return Has(key) ? String(key) : fallback;
}
std::vector<double> YamlMap::Numbers(const std::string& key) const {
  YAML::Node n = Lookup(key);
  if (!n.IsSequence()) throw InputError(fmt::format("{}: expected a list of numbers", At(key)));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v))
      throw InputError(fmt::format("{}: element {} is not a finite number", At(key), i));
    out.push_back(v);
  }
  return out;
}
YamlMap YamlMap::Map(const std::string& key) const {
  return YamlMap(Lookup(key), where_ + ": " + key);
}
YAML::Node YamlMap::Raw(const std::string& key) const { return Lookup(key); }

void YamlMap::RejectUnknownKeys() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (!used_.count(key))
      throw InputError(fmt::format("{} (line {}): unknown key '{}'", where_,
                                   kv.first.Mark().line + 1, Excerpt(key)));
  }
}

std::string FormatDouble(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace ugv
