#include "ugv/sysid/identify.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/registry.h"
#include "ugv/core/text.h"
#include "ugv/sysid/data/preprocess.h"
#include "ugv/sysid/greybox/greybox_family.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/narx_family.h"
#include "ugv/sysid/ss/ss_family.h"

namespace ugv {
namespace {

using Type = IdentifyOption::Type;

struct FamilyTraits {
  using Entry = std::shared_ptr<const ModelFamily>;
  static constexpr const char* kWhat = "model family";
  static std::string NameOf(const Entry& e) { return e->name(); }
  static void Check(const Entry& e, const std::vector<Entry>& registered);
  // The built-in families, in the order help texts list them: one line each.
  static std::vector<Entry> BuiltIn() {
    return {ArxFamily(), NarxFamily(), AutoFamily(), GreyboxFamily(), StateSpaceFamily()};
  }
};
using FamilyRegistry = Registry<FamilyTraits>;

// Every option once: the first row of a name is its declaration.
std::vector<IdentifyOption> MergeRows(const std::vector<std::shared_ptr<const ModelFamily>>& all) {
  std::vector<IdentifyOption> rows = CommonIdentifyOptions();
  for (const auto& f : all)
    for (const IdentifyOption& o : f->options()) {
      bool known = false;
      for (const IdentifyOption& r : rows) known = known || r.name == o.name;
      if (!known) rows.push_back(o);
    }
  return rows;
}

void FamilyTraits::Check(const Entry& e, const std::vector<Entry>& registered) {
  UGV_DEMAND(e != nullptr);
  const std::vector<IdentifyOption> rows = MergeRows(registered);
  for (const IdentifyOption& o : e->options()) {
    if (o.name.empty())
      throw InputError(fmt::format("model family '{}': an option needs a name", e->name()));
    for (const IdentifyOption& r : rows)
      if (r.name == o.name && (r.type != o.type || r.list != o.list))
        throw InputError(fmt::format(
            "model family '{}': option '{}' is declared by another family with another type",
            e->name(), o.name));
  }
}

std::string Join(const std::vector<std::string>& items, const char* separator) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : separator) + i;
  return s;
}

bool Accepts(const ModelFamily& f, const std::string& option) {
  for (const IdentifyOption& o : CommonIdentifyOptions())
    if (o.name == option) return true;
  for (const IdentifyOption& o : f.options())
    if (o.name == option) return true;
  return false;
}

// Checks one given value against its row; returns the reason it is refused ("" if fine).
std::string CheckValue(const IdentifyOption& row, const std::string& value,
                       const std::string& where) {
  if (row.type == Type::kFlag || row.type == Type::kText) return "";
  try {
    const std::vector<std::string> items =
        row.list ? SplitList(value, where) : std::vector<std::string>{value};
    if (items.empty()) return fmt::format("{}: expected a comma-separated list", where);
    for (const std::string& item : items) {
      const double v = row.type == Type::kInt ? static_cast<double>(ParseInt64(item, where))
                                              : ParseDouble(item, where);
      if (v < row.min || v > row.max) {
        if (std::isinf(row.max)) return fmt::format("{}: {} must be >= {}", where, item, row.min);
        if (std::isinf(row.min)) return fmt::format("{}: {} must be <= {}", where, item, row.max);
        return fmt::format("{}: {} is outside {} .. {}", where, item, row.min, row.max);
      }
    }
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

IdentifyOption IdentifyOption::Flag(std::string name, std::string help) {
  IdentifyOption o;
  o.name = std::move(name);
  o.type = Type::kFlag;
  o.help = std::move(help);
  return o;
}

IdentifyOption IdentifyOption::Text(std::string name, std::string help, std::string default_text) {
  IdentifyOption o = Flag(std::move(name), std::move(help));
  o.type = Type::kText;
  o.default_text = std::move(default_text);
  return o;
}

IdentifyOption IdentifyOption::Int(std::string name, std::string help, std::string default_text,
                                   double min, double max) {
  IdentifyOption o = Text(std::move(name), std::move(help), std::move(default_text));
  o.type = Type::kInt;
  o.min = min;
  o.max = max;
  return o;
}

IdentifyOption IdentifyOption::Number(std::string name, std::string help, std::string default_text,
                                      double min, double max) {
  IdentifyOption o = Int(std::move(name), std::move(help), std::move(default_text), min, max);
  o.type = Type::kNumber;
  return o;
}

IdentifyOption IdentifyOption::IntList(std::string name, std::string help, double min, double max) {
  IdentifyOption o = Int(std::move(name), std::move(help), "", min, max);
  o.list = true;
  return o;
}

IdentifyOption IdentifyOption::Selecting() const {
  IdentifyOption o = *this;
  o.selects = true;
  return o;
}

std::vector<IdentifyOption> CommonIdentifyOptions() {
  return {
      IdentifyOption::Int("seed",
                          "Seed of the initialisation (the sigmoid network's random candidate "
                          "units, the grey-box starts; wavelet networks and polynomials do not "
                          "depend on it)",
                          "1", 0, 9.2e18),
      IdentifyOption::Int("max-iterations", "Levenberg-Marquardt iterations per stage (0: none)",
                          "25", 0, 10000),
      IdentifyOption::Int("threads",
                          "Threads of the fit: outputs (or residual blocks) in parallel, and "
                          "the network fits' candidate units, forward selection and refinement "
                          "above 200 parameters (whose results do not depend on it)",
                          "2", 1, 64),
  };
}

// ---- OptionValues

OptionValues::OptionValues(const std::vector<IdentifyOption>& rows,
                           const std::map<std::string, std::string>& given, std::string prefix)
    : rows_(rows), given_(given), prefix_(std::move(prefix)) {
  for (const IdentifyOption& o : CommonIdentifyOptions()) rows_.push_back(o);
}

const IdentifyOption& OptionValues::Row(const std::string& name) const {
  for (const IdentifyOption& r : rows_)
    if (r.name == name) return r;
  UGV_DEMAND(false && "an option the family does not declare");
  return rows_.front();
}

bool OptionValues::given(const std::string& name) const { return given_.count(name) > 0; }

std::string OptionValues::Text(const std::string& name) const {
  const auto it = given_.find(name);
  return it != given_.end() ? it->second : Row(name).default_text;
}

bool OptionValues::Flag(const std::string& name) const {
  UGV_DEMAND(Row(name).type == Type::kFlag);
  const auto it = given_.find(name);
  return it != given_.end() && it->second != "false";
}

int OptionValues::Int(const std::string& name) const { return ParseInt(Text(name), Where(name)); }

long long OptionValues::Int64(const std::string& name) const {
  return ParseInt64(Text(name), Where(name));
}

bool OptionValues::declares(const std::string& name) const {
  for (const IdentifyOption& r : rows_)
    if (r.name == name) return true;
  return false;
}

double OptionValues::Number(const std::string& name) const {
  return ParseDouble(Text(name), Where(name));
}

std::vector<int> OptionValues::IntList(const std::string& name) const {
  const std::string t = Text(name);
  return t.empty() ? std::vector<int>{} : ParseIntList(t, Where(name));
}

// ---- IdentifyRequest

std::string IdentifyRequest::ResolvedFamily() const {
  if (!family.empty()) return ModelFamilyNamed(family, option_prefix + "model")->name();
  std::vector<std::string> implied;
  for (const auto& f : ModelFamilies())
    for (const IdentifyOption& o : f->options())
      if (o.selects && options.count(o.name) && (implied.empty() || implied.back() != f->name()))
        implied.push_back(f->name());
  if (implied.empty()) return "auto";
  std::vector<std::string> fitting;
  for (const std::string& name : implied) {
    bool all = true;
    for (const auto& [option, value] : options)
      all = all && Accepts(*ModelFamilyNamed(name, ""), option);
    if (all) fitting.push_back(name);
  }
  if (fitting.size() == 1) return fitting.front();
  if (implied.size() == 1) return implied.front();  // the option check names the stray option
  throw InputError(
      fmt::format("the options given belong to different model families ({}): give {}model",
                  Join(implied, ", "), option_prefix));
}

bool IdentifyRequest::IsValid(std::string* error) const {
  try {
    Validate();
  } catch (const InputError& e) {
    if (error) *error = e.what();
    return false;
  }
  return true;
}

void IdentifyRequest::Validate() const {
  const auto f = ModelFamilyNamed(ResolvedFamily(), option_prefix + "model");
  const std::vector<IdentifyOption> all = AllIdentifyOptions();
  for (const auto& [name, value] : options) {
    const std::string where = option_prefix + name;
    const IdentifyOption* row = nullptr;
    for (const IdentifyOption& r : all)
      if (r.name == name) row = &r;
    if (row == nullptr) throw InputError(fmt::format("{}: not an identification option", where));
    if (!Accepts(*f, name)) {
      std::vector<std::string> owners;
      for (const auto& g : ModelFamilies())
        if (Accepts(*g, name)) owners.push_back(option_prefix + "model " + g->name());
      throw InputError(fmt::format("{} applies to {}, not {}model {}", where, Join(owners, " or "),
                                   option_prefix, f->name()));
    }
    if (const std::string why = CheckValue(*row, value, where); !why.empty()) throw InputError(why);
  }
  f->CheckOptions(OptionValues(f->options(), options, option_prefix));
}

// ---- the registry

std::unique_ptr<IdentifiedModel> ModelFamily::FromJson(const nlohmann::json&,
                                                       const std::string& where) const {
  throw InputError(
      fmt::format("{}: model family '{}' writes no model files of its own", where, name()));
}

void RegisterModelFamily(std::shared_ptr<const ModelFamily> family) {
  FamilyRegistry::Get().Add(std::move(family));
}

std::vector<std::shared_ptr<const ModelFamily>> ModelFamilies() {
  return FamilyRegistry::Get().All();
}

std::shared_ptr<const ModelFamily> ModelFamilyNamed(const std::string& name,
                                                    const std::string& where) {
  return FamilyRegistry::Get().Named(name, where);
}

std::vector<IdentifyOption> AllIdentifyOptions() { return MergeRows(ModelFamilies()); }

std::unique_ptr<IdentifiedModel> IdentifiedModelFromJson(const nlohmann::json& j,
                                                         const std::string& where) {
  CheckModelHeader(j, where);
  const auto& s = JsonField(j, "structure", where);
  std::vector<std::string> known;
  for (const auto& f : ModelFamilies())
    for (const std::string& structure : f->file_structures()) {
      if (s.is_string() && s.get<std::string>() == structure) return f->FromJson(j, where);
      known.push_back('"' + structure + '"');
    }
  throw InputError(fmt::format("{}: 'structure' must be {}", where, Join(known, ", ")));
}

std::unique_ptr<IdentifiedModel> LoadIdentifiedModel(const std::string& path) {
  const nlohmann::json j = ReadModelJson(path);
  try {
    return IdentifiedModelFromJson(j, path);
  } catch (const nlohmann::json::exception& e) {
    // A field of the wrong JSON type deep inside a map.
    throw InputError(fmt::format("{}: malformed model file: {}", path, e.what()));
  }
}

}  // namespace ugv

namespace ugv {

// ---- the model interface's shared parts

ResidualAnalysis IdentifiedModel::Residuals(const Dataset& data, EvaluationStart start) const {
  return AnalyseResiduals(ResidualSegments(data, start), data.inputs(), data.outputs());
}

void IdentifiedModel::Save(const std::string& path, const nlohmann::json& provenance) const {
  WriteModelJson(path, ToJson(provenance));
}

void RejectNonFiniteMetrics(const DatasetMetrics& m, const std::string& data_name,
                            const std::string& model_name) {
  const std::vector<std::string> bad = NonFiniteMetrics(m);
  if (bad.empty()) return;
  std::string list;
  for (const auto& b : bad) list += (list.empty() ? "" : "; ") + b;
  throw InputError(fmt::format(
      "{}: on the {} data the model's outputs are not finite numbers ({}): its parameters "
      "overflow on this data",
      model_name, data_name, list));
}

// ---- Identify

namespace {

// Scores the fitted model: estimation (from where the fit started it),
// validation (from its first samples), the residual tests of the validation
// data (else of the estimation data).
void Score(const IdentifyRequest& r, EvaluationStart estimation_start, IdentifyResult& out) {
  const IdentifiedModel& model = *out.model;
  const bool has_val = !r.data.validation.empty();
  out.estimation = model.Evaluate(r.data.estimation, estimation_start);
  if (has_val) out.validation = model.Evaluate(r.data.validation, EvaluationStart::kData);
  // A model whose outputs overflow is not written ("fit -nan, model written").
  RejectNonFiniteMetrics(out.estimation, "estimation", "the fitted model");
  if (has_val) RejectNonFiniteMetrics(*out.validation, "validation", "the fitted model");
  if (has_val) out.free_run_error_ratio = FreeRunErrorRatios(out.estimation, *out.validation);
  out.residuals = model.Residuals(has_val ? r.data.validation : r.data.estimation,
                                  has_val ? EvaluationStart::kData : estimation_start);
  out.residuals_title = fmt::format(
      "{} ({})", model.residuals_of_free_run() ? "residuals of the free run" : "residuals",
      has_val ? "validation" : "estimation");
}

}  // namespace

IdentifyResult Identify(const IdentifyRequest& r) {
  r.Validate();
  const auto family = ModelFamilyNamed(r.ResolvedFamily(), r.option_prefix + "model");
  const OptionValues values(family->options(), r.options, r.option_prefix);
  const auto start = std::chrono::steady_clock::now();
  FamilyFit fit = family->Fit(values, r);
  UGV_DEMAND(fit.model != nullptr);
  IdentifyResult out;
  out.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.family = family->name();
  out.model = std::move(fit.model);
  out.details = std::move(fit.details);
  out.interrupted = fit.interrupted;
  Score(r, fit.estimation_start, out);
  out.summary = std::move(fit.summary);
  out.summary["preprocessing"] = Describe(r.data.preprocessing);
  fit.file_summary["preprocessing"] = out.summary["preprocessing"];
  out.provenance = {{"command", r.command_line},
                    {"data", r.data_path},
                    {"preprocessing", PreprocessingToJson(r.data.preprocessing)},
                    {"summary", fit.file_summary},
                    {"estimation", MetricsToJson(out.estimation)}};
  if (out.validation) out.provenance["validation"] = MetricsToJson(*out.validation);
  return out;
}

nlohmann::json IdentifyResult::ReportJson() const {
  nlohmann::json r = ResidualsToJson(residuals);
  r["data"] = validation ? "validation" : "estimation";
  return {{"estimation", MetricsToJson(estimation)},
          {"validation", validation ? MetricsToJson(*validation) : nlohmann::json(nullptr)},
          {"free_run_error_ratio",
           validation ? nlohmann::json(free_run_error_ratio) : nlohmann::json(nullptr)},
          {"residuals", r},
          {"model", summary},
          {"fit_time_s", fit_time_s}};
}

std::string IdentifyResult::ReportText() const {
  std::string s = details + FormatMetrics("estimation", estimation);
  if (validation) {
    s += FormatMetrics("validation", *validation);
    s += "free-run RMSE, validation / estimation:";
    for (std::size_t i = 0; i < free_run_error_ratio.size(); ++i)
      s += fmt::format(" {} {:.3g}", validation->outputs[i].name, free_run_error_ratio[i]);
    s += fmt::format(" (a ratio above {:g}: the model fits its own excitation)\n",
                     kGeneralisationWarnRatio);
  }
  return s + FormatResiduals(residuals_title, residuals);
}

void IdentifyResult::Save(const std::string& path) const {
  UGV_DEMAND(model != nullptr);
  model->Save(path, provenance);
}

}  // namespace ugv
