#pragma once
// Parameter tables (docs/tuning.md, "Parameter tables"): one table per controller
// (and one for the APF gains) is the only place where a parameter's name, unit,
// default, accepted range, default tuning bounds and help line are written.
// Everything else is generated from it: the list of names, the checks of a
// value given by name (unknown name, finiteness, range, relations between
// parameters), the help text of `ugv tune --help`, and the default search space
// of `ugv tune`.
//
//   const BoundParameterTable<GainParams> kTable("gains", {
//       // name, unit, default, range, tuning bounds, help;  the field it sets
//       {{"k", "1/s", 0.5, Above(0), LogBounds(0.05, 5), "proportional gain"},
//        &FieldOf<&GainParams::k>}});
//
// Values are kept in table order (std::vector<double>, ParameterValues), so
// the order of a table's rows is the order of the tuning vector.

#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/core/error.h"

namespace ugv {

/// Numbers by name, as a settings file, a mission file, a ROS parameter or a CLI gives them.
using NamedValues = std::map<std::string, double>;

/// The values a parameter accepts: an interval whose ends may be open or absent
/// (infinite); always finite values.
struct ParameterRange {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
  const char* max_label = nullptr;  ///< how to write max in texts (e.g. "pi"); null: the number
  bool Contains(double v) const;
  /// "> 0", ">= 0", "<= 0", "0 < x < 1", "0 <= x <= 1", "any finite value".
  std::string Text() const;
};

inline ParameterRange AnyValue() { return {}; }
/// (lo, inf)
inline ParameterRange Above(double lo) {
  return {lo, std::numeric_limits<double>::infinity(), true};
}
/// [lo, inf)
inline ParameterRange AtLeast(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
/// (-inf, hi]
inline ParameterRange AtMost(double hi, const char* label = nullptr) {
  return {-std::numeric_limits<double>::infinity(), hi, false, false, label};
}
/// (lo, hi)
inline ParameterRange OpenInterval(double lo, double hi) { return {lo, hi, true, true}; }
/// (lo, hi]
inline ParameterRange LeftOpenInterval(double lo, double hi) { return {lo, hi, true, false}; }

/// Default search bounds of `ugv tune` for a parameter, z in [0, 1] mapped linearly
/// or (log) on a log scale; a bounds file (--bounds) may override them.
struct TuneBounds {
  double lo = 0.0, hi = 0.0;
  bool log = false;
};
inline std::optional<TuneBounds> LinearBounds(double lo, double hi) {
  return TuneBounds{lo, hi, false};
}
inline std::optional<TuneBounds> LogBounds(double lo, double hi) {
  return TuneBounds{lo, hi, true};
}
inline constexpr std::nullopt_t kNotTuned = std::nullopt;

/// One row of a table.
struct ParameterSpec {
  std::string name;
  std::string unit;  ///< "" for a dimensionless value
  double default_value = 0.0;
  ParameterRange range;
  std::optional<TuneBounds> tune;  ///< none: not searched by default
  std::string help;                ///< one line
  /// The default is the control loop's sample time (default_value where there is none).
  bool loop_sample_time = false;
};

class ParameterTable;

/// The values of a table, in its row order (ParameterTable::Lookup gives them by name).
using ParameterLookup = std::function<double(std::string_view name)>;

/// A check between parameters, e.g. v_max > v_min. When `holds` is false the
/// error is "<who>: <name> = <value> is out of range (<text>)".
struct ParameterRelation {
  std::string name;  ///< the parameter the error names
  std::string text;  ///< the condition in words, e.g. "> v_min"
  std::function<bool(const ParameterLookup& value)> holds;
};

class ParameterTable {
 public:
  /// Throws InputError for an empty or repeated name, a default outside its
  /// range, or tuning bounds outside the range, with lo > hi, log with lo <= 0,
  /// or not containing the default.
  ParameterTable(std::string owner, std::vector<ParameterSpec> rows,
                 std::vector<ParameterRelation> relations = {});

  /// Whose parameters: "smc", "apf", ... (the prefix of every message).
  const std::string& owner() const { return owner_; }
  const std::vector<ParameterSpec>& rows() const { return rows_; }
  const std::vector<ParameterRelation>& relations() const { return relations_; }
  std::size_t size() const { return rows_.size(); }
  const ParameterSpec& operator[](std::size_t i) const { return rows_[i]; }

  std::optional<std::size_t> Find(std::string_view name) const;
  /// The row of `name`; throws InputError "<who>: unknown setting 'x' (known: a, b, ...)".
  std::size_t IndexOf(std::string_view name, const std::string& who) const;
  std::vector<std::string> Names() const;
  /// "a, b, c" in row order.
  std::string NameList() const;
  /// "<where>: <owner>", or the owner alone when `where` is empty.
  std::string Who(const std::string& where) const;

  /// Every default, in row order (`sample_time_s` for the loop_sample_time rows).
  std::vector<double> Defaults(double sample_time_s = 0.1) const;
  /// Sets the values named in `overrides`, then Check. Throws InputError naming
  /// an unknown name (and the known ones), a non-finite value, a value out of
  /// its range or a relation that does not hold.
  void Apply(std::vector<double>& values, const NamedValues& overrides,
             const std::string& who) const;
  /// Throws InputError "<who>: <name> = <value> is out of range (<range>)" for the
  /// first value out of its range, then for the first relation that does not hold.
  void Check(const std::vector<double>& values, const std::string& who) const;
  /// The values by name.
  NamedValues ToMap(const std::vector<double>& values) const;
  ParameterLookup Lookup(const std::vector<double>& values) const;

  /// One line per parameter: name, unit, default, range, default tuning bounds, help;
  /// then the relations. Every line starts with `indent`.
  std::string Help(const std::string& indent = "  ") const;

 private:
  std::string owner_;
  std::vector<ParameterSpec> rows_;
  std::vector<ParameterRelation> relations_;
};

/// The values of one table, complete and in row order: what a controller is made from.
class ParameterValues {
 public:
  ParameterValues() = default;
  ParameterValues(std::shared_ptr<const ParameterTable> table, std::vector<double> values);
  const ParameterTable& table() const { return *table_; }
  const std::shared_ptr<const ParameterTable>& table_ptr() const { return table_; }
  const std::vector<double>& values() const { return values_; }
  std::size_t size() const { return values_.size(); }
  double operator[](std::size_t i) const { return values_[i]; }
  /// The value of `name` (a name of the table: anything else is a bug).
  double At(std::string_view name) const;
  /// Sets row i without a check (the caller checks, e.g. with table().Check).
  void Set(std::size_t i, double v) { values_[i] = v; }
  NamedValues ToMap() const { return table_->ToMap(values_); }
  bool operator==(const ParameterValues& o) const {
    return values_ == o.values_ &&
           (table_ == o.table_ || (table_ && o.table_ && table_->owner() == o.table_->owner()));
  }

 private:
  std::shared_ptr<const ParameterTable> table_;
  std::vector<double> values_;
};

/// A field of a parameter struct, possibly nested: FieldOf<&Params::q1> or
/// FieldOf<&Params::actuation, &ActuationParams::v_max>, as a function pointer.
template <auto... Members, class Params>
double& FieldOf(Params& p) {
  return (p.*....*Members);
}

/// A table whose rows each set a field of `Params` (a controller's parameter struct).
template <class Params>
class BoundParameterTable {
 public:
  using Field = double& (*)(Params&);
  struct Row {
    ParameterSpec spec;
    Field field;
  };

  BoundParameterTable(std::string owner, std::vector<Row> rows,
                      std::vector<ParameterRelation> relations = {}) {
    std::vector<ParameterSpec> specs;
    for (Row& r : rows) {
      specs.push_back(std::move(r.spec));
      fields_.push_back(r.field);
    }
    table_ = std::make_shared<const ParameterTable>(std::move(owner), std::move(specs),
                                                    std::move(relations));
  }

  const std::shared_ptr<const ParameterTable>& table() const { return table_; }

  /// Every field of `p` at its default.
  void SetDefaults(Params& p, double sample_time_s = 0.1) const {
    Set(p, table_->Defaults(sample_time_s));
  }
  void Set(Params& p, const std::vector<double>& values) const {
    UGV_DEMAND(values.size() == fields_.size());
    for (std::size_t i = 0; i < fields_.size(); ++i) fields_[i](p) = values[i];
  }
  /// `base` with the values of `v` (a complete set of this table's values).
  Params With(Params base, const ParameterValues& v) const {
    UGV_DEMAND(v.table().owner() == table_->owner());
    Set(base, v.values());
    return base;
  }
  std::vector<double> ValuesOf(Params p) const {
    std::vector<double> v;
    for (const Field f : fields_) v.push_back(f(p));
    return v;
  }
  /// Throws InputError as ParameterTable::Check.
  void Check(const Params& p, const std::string& who) const { table_->Check(ValuesOf(p), who); }
  /// `p` with `settings` set by name, checked (Controller::Configure).
  Params Configured(Params p, const NamedValues& settings, const std::string& who) const {
    std::vector<double> v = ValuesOf(p);
    table_->Apply(v, settings, who);
    Set(p, v);
    return p;
  }
  NamedValues Settings(const Params& p) const { return table_->ToMap(ValuesOf(p)); }

 private:
  std::shared_ptr<const ParameterTable> table_;
  std::vector<Field> fields_;
};

}  // namespace ugv
