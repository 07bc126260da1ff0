#pragma once
// Strict YAML reading: every error names the file, the line and the key, and
// keys that are not understood are errors (a typo must not silently become a
// default).

#include <yaml-cpp/yaml.h>

#include <set>
#include <string>
#include <vector>

namespace ugv {

/// Configuration files (missions, manifests, uncertainty, twin parameters) are
/// small; a larger file is refused before it is parsed.
inline constexpr unsigned long long kMaxYamlFileBytes = 16ull << 20;

/// Parses a YAML file; throws InputError "FILE:LINE: ..." on a syntax error, a
/// duplicate key in any mapping, a missing file or one above kMaxYamlFileBytes.
YAML::Node LoadYamlFile(const std::string& path);

/// A YAML mapping read key by key, remembering which keys were consumed.
class YamlMap {
 public:
  /// `where` is how messages name this mapping, e.g. "twin.yaml: left_motor".
  YamlMap(YAML::Node node, std::string where);

  bool Has(const std::string& key) const;
  double Number(const std::string& key) const;
  double Number(const std::string& key, double fallback) const;
  int Integer(const std::string& key) const;
  int Integer(const std::string& key, int fallback) const;
  bool Boolean(const std::string& key, bool fallback) const;
  std::string String(const std::string& key) const;
  std::string String(const std::string& key, const std::string& fallback) const;
  std::vector<double> Numbers(const std::string& key) const;
  YamlMap Map(const std::string& key) const;
  YAML::Node Raw(const std::string& key) const;
  /// Throws InputError naming the first key that was never read.
  void RejectUnknownKeys() const;
  const std::string& where() const { return where_; }
  /// The file line (1-based) of `key`, or of the mapping itself when the key is absent.
  int Line(const std::string& key) const;
  const YAML::Node& node() const { return node_; }

 private:
  YAML::Node Lookup(const std::string& key) const;
  std::string At(const std::string& key) const;

  YAML::Node node_;
  std::string where_;
  mutable std::set<std::string> used_;
};

/// Formats a double with the shortest representation that round-trips
/// (used wherever files must be byte-for-byte reproducible).
std::string FormatDouble(double v);

}  // namespace ugv
