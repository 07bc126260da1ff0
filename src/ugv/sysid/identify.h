#pragma once
// Identification as one library call (docs/identification.md, "Identify"):
//
//   IdentifyRequest r;
//   r.family = "narx";                                  // or "" / "auto", "arx", "greybox", ...
//   r.options = {{"nonlinearity", "sigmoidnet"}, {"units", "10"}};
//   r.data = LoadDataSource(source);
//   IdentifyResult result = Identify(r);                // fit, scores, residual tests
//   result.Save("model.json");
//
// A model family (ModelFamily) is a registry entry: its name, the options it
// accepts (a table of IdentifyOption rows: name, type, range, default, help),
// how it reads its model files, and its fit. The command line makes one flag
// of every row; the request validates itself against the rows (IsValid, as
// Ceres' Solver::Options::IsValid). Adding a family is its own files plus one
// line in the registry's list (identify.cpp), or RegisterModelFamily.
//
// Family resolution: an empty family is the one the options imply. A row
// marked `selects` implies its family ("structure" a grey box, "units" a
// NARX); of the families so implied, the one that accepts every given option
// is taken; none implied: "auto", the automatic choice.

#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/identified_model.h"
#include "ugv/sysid/narx/refine.h"

namespace ugv {

/// One option of a model family.
struct IdentifyOption {
  enum class Type { kFlag, kInt, kNumber, kText };
  std::string name;  ///< "units"; the command line's --units
  Type type = Type::kText;
  std::string help;          ///< one line
  std::string default_text;  ///< the value when not given, shown in help ("": none)
  /// Range of kInt and kNumber values (each item of a list).
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool list = false;     ///< a comma-separated list of kInt / kNumber values
  bool selects = false;  ///< giving it implies the family (see the top of this file)

  static IdentifyOption Flag(std::string name, std::string help);
  static IdentifyOption Text(std::string name, std::string help, std::string default_text = "");
  static IdentifyOption Int(std::string name, std::string help, std::string default_text,
                            double min, double max);
  static IdentifyOption Number(std::string name, std::string help, std::string default_text,
                               double min, double max);
  /// A comma-separated list of integers, each in [min, max].
  static IdentifyOption IntList(std::string name, std::string help, double min, double max);
  /// This row with `selects` set.
  IdentifyOption Selecting() const;
};

/// How the rows of a request are read (a family's Fit sees its options only through it).
class OptionValues {
 public:
  OptionValues(const std::vector<IdentifyOption>& rows,
               const std::map<std::string, std::string>& given, std::string prefix);
  bool given(const std::string& name) const;
  /// Whether the family has the option (common options included).
  bool declares(const std::string& name) const;
  /// The given value, else the row's default (a kFlag: whether given).
  bool Flag(const std::string& name) const;
  int Int(const std::string& name) const;
  long long Int64(const std::string& name) const;
  double Number(const std::string& name) const;
  std::string Text(const std::string& name) const;
  std::vector<int> IntList(const std::string& name) const;
  /// `name` as the caller spells it in messages ("--units" for the CLI).
  std::string Where(const std::string& name) const { return prefix_ + name; }

 private:
  const IdentifyOption& Row(const std::string& name) const;
  std::vector<IdentifyOption> rows_;
  std::map<std::string, std::string> given_;
  std::string prefix_;
};

struct IdentifyRequest {
  /// A registered family ("arx", "narx", "auto", "greybox", ...); empty: implied
  /// by the options.
  std::string family;
  /// Given options by name, the value as text ("" for a flag).
  std::map<std::string, std::string> options;
  RoleSplit data;  ///< estimation (and optional validation) data, preprocessed
  /// How the caller names options in messages: the command line sets "--".
  std::string option_prefix;
  std::string command_line;                      ///< provenance: the command that made the model
  std::string data_path;                         ///< provenance: where the data came from
  const std::atomic<bool>* interrupt = nullptr;  ///< set to stop, keeping the best so far
  std::function<void(const FitProgress&)> progress;
  /// One-line notes on long steps ("choosing orders on held-out estimation data").
  std::function<void(const std::string&)> status;

  /// The family the request resolves to; throws InputError as IsValid reports.
  std::string ResolvedFamily() const;
  /// False, with the reason in *error (naming the option as the caller
  /// spells it), for an unknown family or option, an option of another
  /// family, or a value of the wrong type or outside its range. The data are
  /// checked by Identify.
  bool IsValid(std::string* error) const;
  /// Throws InputError with IsValid's reason.
  void Validate() const;
};

/// What Identify returns: the model and its report.
struct IdentifyResult {
  std::string family;  ///< the family that fitted it
  std::unique_ptr<IdentifiedModel> model;
  nlohmann::json summary;  ///< the family's report ("model" of `identify --json`)
  std::string details;     ///< the same for terminals, before the metrics
  DatasetMetrics estimation;
  std::optional<DatasetMetrics> validation;
  /// Per output: validation over estimation free-run RMSE (FreeRunErrorRatios;
  /// empty without validation data). Above kGeneralisationWarnRatio the model
  /// fits its own excitation better than the system.
  std::vector<double> free_run_error_ratio;
  ResidualAnalysis residuals;  ///< of the validation data, else of the estimation data
  std::string residuals_title;
  double fit_time_s = 0.0;
  bool interrupted = false;   ///< stopped early: the best model so far
  nlohmann::json provenance;  ///< written into the model file

  /// {"estimation", "validation" (null without), "free_run_error_ratio" ([per
  /// output], null without validation), "residuals", "model", "fit_time_s"}.
  nlohmann::json ReportJson() const;
  /// Details, metrics and residual tests for terminals.
  std::string ReportText() const;
  /// Writes the model with its provenance (atomically).
  void Save(const std::string& path) const;
};

/// Validates, fits and scores (validation data never takes part in the fit).
/// Throws InputError for an invalid request, data the family cannot fit, or
/// a fitted model whose outputs are not finite on the data.
IdentifyResult Identify(const IdentifyRequest& request);

/// What a family's fit hands back to Identify.
struct FamilyFit {
  std::unique_ptr<IdentifiedModel> model;
  nlohmann::json summary;       ///< report (IdentifyResult::summary)
  nlohmann::json file_summary;  ///< the same without what differs between runs (timings)
  std::string details;          ///< IdentifyResult::details
  /// Where the estimation data's free runs start in the report.
  EvaluationStart estimation_start = EvaluationStart::kData;
  bool interrupted = false;
};

class ModelFamily {
 public:
  virtual ~ModelFamily() = default;
  /// Registry name: the value of the request's family (the CLI's --model).
  virtual std::string name() const = 0;
  /// One line for help texts.
  virtual std::string summary() const = 0;
  /// Every option it accepts (the common ones, CommonIdentifyOptions, are
  /// accepted by all and need not be listed).
  virtual std::vector<IdentifyOption> options() const = 0;
  /// The "structure" values of the model files it reads (none: it makes
  /// models of other families, as "auto").
  virtual std::vector<std::string> file_structures() const { return {}; }
  /// Reads a model file's JSON (header checked) of one of file_structures();
  /// throws InputError naming `where` for a malformed one.
  virtual std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                                    const std::string& where) const;
  /// Named choices of an option for help texts ("Nonlinearities" of option
  /// "nonlinearity": name and one line each).
  struct Choices {
    std::string title, option;
    std::vector<std::pair<std::string, std::string>> rows;
  };
  virtual std::vector<Choices> choices() const { return {}; }
  /// Checks between options that need no data (e.g. an unknown preset);
  /// throws InputError naming the option.
  virtual void CheckOptions(const OptionValues& options) const { (void)options; }
  /// Fits request.data.estimation.
  virtual FamilyFit Fit(const OptionValues& options, const IdentifyRequest& request) const = 0;
};

/// seed, max-iterations, threads: accepted by every family.
std::vector<IdentifyOption> CommonIdentifyOptions();
/// Adds a family; throws InputError for an empty name, one already
/// registered, or an option declared twice with different types.
void RegisterModelFamily(std::shared_ptr<const ModelFamily> family);
std::vector<std::shared_ptr<const ModelFamily>> ModelFamilies();
/// Throws InputError naming `where` and the registered names for an unknown one.
std::shared_ptr<const ModelFamily> ModelFamilyNamed(const std::string& name,
                                                    const std::string& where);
/// Every option of every family (the common ones first), each name once.
std::vector<IdentifyOption> AllIdentifyOptions();

/// A model file of any registered family. Throws InputError naming the file
/// (and field) for a missing or malformed file or an unknown structure.
std::unique_ptr<IdentifiedModel> LoadIdentifiedModel(const std::string& path);
/// The same from a model file's JSON (`where` names it in messages).
std::unique_ptr<IdentifiedModel> IdentifiedModelFromJson(const nlohmann::json& j,
                                                         const std::string& where);

/// Throws InputError listing the non-finite metrics (NonFiniteMetrics) of
/// `model_name` on `data_name` data.
void RejectNonFiniteMetrics(const DatasetMetrics& m, const std::string& data_name,
                            const std::string& model_name);

}  // namespace ugv
