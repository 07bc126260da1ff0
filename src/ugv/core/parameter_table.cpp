#include "ugv/core/parameter_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>

namespace ugv {
namespace {

std::string Number(double v) { return fmt::format("{}", v); }

std::string UnitText(const ParameterSpec& s) { return s.unit.empty() ? "-" : s.unit; }

std::string DefaultText(const ParameterSpec& s) {
  return s.loop_sample_time ? fmt::format("Ts ({})", Number(s.default_value))
                            : Number(s.default_value);
}

std::string TuneText(const ParameterSpec& s) {
  if (!s.tune) return "-";
  return fmt::format("[{}, {}]{}", Number(s.tune->lo), Number(s.tune->hi),
                     s.tune->log ? " log" : "");
}

}  // namespace

bool ParameterRange::Contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string ParameterRange::Text() const {
  const bool has_min = std::isfinite(min), has_max = std::isfinite(max);
  const std::string hi = max_label != nullptr ? std::string(max_label) : Number(max);
  if (has_min && has_max)
    return fmt::format("{} {} x {} {}", Number(min),
                       min_open ? "<" : "<=", max_open ? "<" : "<=", hi);
  if (has_min) return fmt::format("{} {}", min_open ? ">" : ">=", Number(min));
  if (has_max) return fmt::format("{} {}", max_open ? "<" : "<=", hi);
  return "any finite value";
}

ParameterTable::ParameterTable(std::string owner, std::vector<ParameterSpec> rows,
                               std::vector<ParameterRelation> relations)
    : owner_(std::move(owner)), rows_(std::move(rows)), relations_(std::move(relations)) {
  auto bad = [&](const ParameterSpec& s, const std::string& what) {
    throw InputError(fmt::format("parameter table '{}': {}: {}", owner_, s.name, what));
  };
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const ParameterSpec& s = rows_[i];
    if (s.name.empty())
      throw InputError(fmt::format("parameter table '{}': a row without a name", owner_));
    for (std::size_t j = 0; j < i; ++j)
      if (rows_[j].name == s.name) bad(s, "named twice");
    if (!s.range.Contains(s.default_value))
      bad(s, fmt::format("the default {} is out of range ({})", Number(s.default_value),
                         s.range.Text()));
    if (!s.tune) continue;
    const TuneBounds& b = *s.tune;
    if (!(b.lo <= b.hi)) bad(s, fmt::format("tuning bounds lo = {} > hi = {}", b.lo, b.hi));
    if (b.log && !(b.lo > 0)) bad(s, fmt::format("log tuning bounds need lo > 0 (lo = {})", b.lo));
    if (!s.range.Contains(b.lo) || !s.range.Contains(b.hi))
      bad(s, fmt::format("tuning bounds [{}, {}] are out of range ({})", Number(b.lo), Number(b.hi),
                         s.range.Text()));
    if (!(s.default_value >= b.lo && s.default_value <= b.hi))
      bad(s, fmt::format("the default {} is outside its tuning bounds [{}, {}]",
                         Number(s.default_value), Number(b.lo), Number(b.hi)));
  }
  for (const ParameterRelation& r : relations_)
    if (!Find(r.name) || !r.holds)
      throw InputError(
          fmt::format("parameter table '{}': relation '{} {}' names no parameter or has no check",
                      owner_, r.name, r.text));
}

std::optional<std::size_t> ParameterTable::Find(std::string_view name) const {
  for (std::size_t i = 0; i < rows_.size(); ++i)
    if (rows_[i].name == name) return i;
  return std::nullopt;
}

std::size_t ParameterTable::IndexOf(std::string_view name, const std::string& who) const {
  if (const auto i = Find(name)) return *i;
  throw InputError(fmt::format("{}: unknown setting '{}' (known: {})", who, name, NameList()));
}

std::vector<std::string> ParameterTable::Names() const {
  std::vector<std::string> names;
  for (const ParameterSpec& s : rows_) names.push_back(s.name);
  return names;
}

std::string ParameterTable::NameList() const {
  std::string s;
  for (const ParameterSpec& r : rows_) s += (s.empty() ? "" : ", ") + r.name;
  return s;
}

std::string ParameterTable::Who(const std::string& where) const {
  return where.empty() ? owner_ : where + ": " + owner_;
}

std::vector<double> ParameterTable::Defaults(double sample_time_s) const {
  std::vector<double> v;
  for (const ParameterSpec& s : rows_)
    v.push_back(s.loop_sample_time ? sample_time_s : s.default_value);
  return v;
}

void ParameterTable::Apply(std::vector<double>& values, const NamedValues& overrides,
                           const std::string& who) const {
  UGV_DEMAND(values.size() == rows_.size());
  for (const auto& [name, value] : overrides) {
    const std::size_t i = IndexOf(name, who);
    if (!std::isfinite(value))
      throw InputError(fmt::format("{}: setting '{}' must be finite", who, name));
    values[i] = value;
  }
  Check(values, who);
}

void ParameterTable::Check(const std::vector<double>& values, const std::string& who) const {
  UGV_DEMAND(values.size() == rows_.size());
  for (std::size_t i = 0; i < rows_.size(); ++i)
    if (!rows_[i].range.Contains(values[i]))
      throw InputError(fmt::format("{}: {} = {} is out of range ({})", who, rows_[i].name,
                                   values[i], rows_[i].range.Text()));
  if (relations_.empty()) return;
  const ParameterLookup value = Lookup(values);
  for (const ParameterRelation& r : relations_)
    if (!r.holds(value))
      throw InputError(
          fmt::format("{}: {} = {} is out of range ({})", who, r.name, value(r.name), r.text));
}

NamedValues ParameterTable::ToMap(const std::vector<double>& values) const {
  UGV_DEMAND(values.size() == rows_.size());
  NamedValues out;
  for (std::size_t i = 0; i < rows_.size(); ++i) out[rows_[i].name] = values[i];
  return out;
}

ParameterLookup ParameterTable::Lookup(const std::vector<double>& values) const {
  return [this, &values](std::string_view name) {
    const auto i = Find(name);
    UGV_DEMAND(i.has_value());
    return values[*i];
  };
}

std::string ParameterTable::Help(const std::string& indent) const {
  std::vector<std::array<std::string, 5>> cells;
  cells.push_back({"name", "unit", "default", "range", "tuning bounds"});
  for (const ParameterSpec& s : rows_)
    cells.push_back({s.name, UnitText(s), DefaultText(s), s.range.Text(), TuneText(s)});
  std::array<std::size_t, 5> width{};
  for (const auto& row : cells)
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  std::string out;
  for (std::size_t r = 0; r < cells.size(); ++r) {
    std::string line = indent;
    for (std::size_t c = 0; c < cells[r].size(); ++c)
      line += fmt::format("{:<{}}  ", cells[r][c], width[c]);
    line += r == 0 ? "meaning" : rows_[r - 1].help;
    out += line + "\n";
  }
  for (const ParameterRelation& rel : relations_)
    out += fmt::format("{}and {} {}\n", indent, rel.name, rel.text);
  return out;
}

ParameterValues::ParameterValues(std::shared_ptr<const ParameterTable> table,
                                 std::vector<double> values)
    : table_(std::move(table)), values_(std::move(values)) {
  UGV_DEMAND(table_ != nullptr && values_.size() == table_->size());
}

double ParameterValues::At(std::string_view name) const {
  const auto i = table_->Find(name);
  UGV_DEMAND(i.has_value());
  return values_[*i];
}

}  // namespace ugv
