#include "ugv/sysid/greybox/greybox_family.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <stdexcept>

#include "ugv/core/error.h"
#include "ugv/core/text.h"
#include "ugv/sysid/greybox/greybox_file.h"
#include "ugv/sysid/greybox/greybox_fit.h"
#include "ugv/sysid/greybox/greybox_registry.h"
#include "ugv/sysid/greybox/hybrid.h"
#include "ugv/sysid/greybox/hybrid_fit.h"

namespace ugv {

// ---- the model

std::unique_ptr<IdentifiedModel> GreyboxIdentified::Clone() const {
  return std::make_unique<GreyboxIdentified>(model_);
}

namespace {

GreyboxStart StartOf(EvaluationStart s) {
  return s == EvaluationStart::kEstimated ? GreyboxStart::kEstimated : GreyboxStart::kData;
}

}  // namespace

ModelRuns GreyboxIdentified::Run(const Experiment& x) const {
  // An output-error model predicts by its free run.
  const Eigen::MatrixXd sim = model_.Simulate(x);
  return {sim, sim};
}

DatasetMetrics GreyboxIdentified::Evaluate(const Dataset& data, EvaluationStart start) const {
  return EvaluateGreybox(model_, data, StartOf(start));
}

std::vector<ResidualSegment> GreyboxIdentified::ResidualSegments(const Dataset& data,
                                                                 EvaluationStart start) const {
  return GreyboxResidualSegments(model_, data, StartOf(start));
}

nlohmann::json GreyboxIdentified::ToJson(const nlohmann::json& provenance) const {
  return GreyboxToJson(model_, provenance);
}

std::unique_ptr<PlantModel> GreyboxIdentified::MakePlant() const {
  return std::make_unique<GreyboxPlant>(model_);
}

namespace {

using Type = IdentifyOption::Type;

std::vector<IdentifyOption> GreyboxRows() {
  using O = IdentifyOption;
  return {
      O::Text("structure", "Grey-box structure: " + GreyboxStructureList()).Selecting(),
      O::Text("init",
              "Grey-box start: a saved model's parameter values and fitted initial states (its "
              "structure is the default structure); fix, free and set apply on top")
          .Selecting(),
      O::Text("initial-state",
              "Grey-box initial states: fixed (at rest), data (from the first sample) or fit (per "
              "estimation experiment)",
              "data"),
      O::Text("fix", "Grey-box parameters to hold at their values: NAME[,NAME]"),
      O::Text("free", "Grey-box parameters to estimate: NAME[,NAME]"),
      O::Text("set", "Grey-box parameter values (start or fixed): NAME=VALUE[,...]"),
      O::Int("substeps", "Grey-box RK4 steps per sample (default: the structure's)", "", 1, 100000),
      O::Int("starts",
             "Grey-box starts: the first from the values, the others from random multiples (1/3 "
             ".. 3, of the seed) of them; the lowest estimation cost wins",
             "1", 1, 10000),
      O::IntList("window",
                 "Simulation-error windows per stage, samples N[,N] (0: whole experiments)", 0,
                 std::numeric_limits<double>::infinity()),
      O::Int("residual-units",
             "Grey-box hybrid: hidden tanh units of a residual network added to the state "
             "derivative and fitted with the parameters, from the grey box's fit (or the init "
             "model of it); 0: the grey box alone",
             "0", 0, kHybridMaxUnits),
      O::Int("residual-draws",
             "Grey-box hybrid: draws of the network's input weights (of the seed), each fitted; "
             "the lowest cost is kept",
             "2", 1, 100),
      O::Number("residual-prior",
                "Grey-box hybrid: prior standard deviation of the network's (scaled) weights; the "
                "L2 penalty on them is the grey box's residual variance over its square",
                "0.1", 1e-6, 1e6),
      O::Number("residual-tail",
                "Grey-box hybrid: fraction of every estimation experiment held out to check the "
                "network (fitted on the rest, kept only if it predicts the held-out part better "
                "than the grey box; 0: no check)",
                "0.125", 0, 0.5),
  };
}

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

/// init: the start values of a saved model of the same structure, and the
/// initial states it estimated (a refit with initial states "fit" starts each
/// experiment of the same name from them). Which parameters are free stays the
/// structure's default, for fix / free to change.
void ApplyInitModel(GreyboxModel& m, const GreyboxModel& init, const std::string& where) {
  // A hybrid starts from a model of its grey box too (its network then from scratch).
  const auto base = HybridBase(m.structure());
  if (init.structure().name() != m.structure().name() &&
      !(base && init.structure().name() == base->name()))
    throw InputError(fmt::format("{}: a {} model, not {}", where, init.structure().name(),
                                 m.structure().name()));
  for (const GreyboxParameter& p : init.parameters())
    m.mutable_parameters()[static_cast<std::size_t>(m.IndexOf(p.name, where))].value = p.value;
  GreyboxEstimate& est = m.mutable_estimate();
  est.experiments = init.estimate().experiments;
  est.initial_states = init.estimate().initial_states;
  if (init.initial_states() == InitialStates::kFixed && m.initial_states() == InitialStates::kFixed)
    m.set_fixed_initial_state(init.fixed_initial_state());
}

/// fix / free / set applied to the structure's defaults (or init's values).
void ApplyParameterOptions(GreyboxModel& m, const OptionValues& o) {
  auto param = [&](const std::string& name, const char* option) -> GreyboxParameter& {
    return m.mutable_parameters()[static_cast<std::size_t>(m.IndexOf(name, o.Where(option)))];
  };
  for (const auto& name : SplitNameList(o.Text("fix"), o.Where("fix")))
    param(name, "fix").fixed = true;
  for (const auto& name : SplitNameList(o.Text("free"), o.Where("free")))
    param(name, "free").fixed = false;
  for (const auto& item : SplitList(o.Text("set"), o.Where("set"))) {
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw InputError(fmt::format("{} {}: give NAME=VALUE", o.Where("set"), item));
    const std::string name = item.substr(0, eq), text = item.substr(eq + 1);
    GreyboxParameter& p = param(name, "set");
    try {
      std::size_t used = 0;
      p.value = std::stod(text, &used);
      if (used != text.size()) throw std::invalid_argument(text);
    } catch (const std::exception&) {
      throw InputError(fmt::format("{} {}: '{}' is not a number", o.Where("set"), item, text));
    }
  }
  m.Validate(o.Where("set"));
}

nlohmann::json ParametersJson(const GreyboxModel& m) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t k = 0; k < m.parameters().size(); ++k) {
    const GreyboxParameter& p = m.parameters()[k];
    const auto [lo, hi] = GreyboxInterval(m, k);
    const double sd = k < m.estimate().std_dev.size() ? m.estimate().std_dev[k] : NAN;
    out.push_back({{"name", p.name},
                   {"unit", p.unit},
                   {"value", p.value},
                   {"fixed", p.fixed},
                   {"std_dev", Number(sd)},
                   {"ci95", {Number(lo), Number(hi)}},
                   {"at_bound", !p.fixed && (p.value <= p.lower || p.value >= p.upper)}});
  }
  return out;
}

std::string ParameterTable(const GreyboxModel& m) {
  std::string s = fmt::format("  {:<30} {:>12} {:>11} {:>25}  {}\n", "parameter", "value",
                              "std dev", "95 % interval", "unit");
  int weights = 0;
  double sum_sq = 0.0, largest = 0.0;
  bool off = true;  // every output weight fixed at zero
  for (std::size_t k = 0; k < m.parameters().size(); ++k) {
    const GreyboxParameter& p = m.parameters()[k];
    if (p.name.rfind("residual_", 0) == 0 && HybridUnits(m.structure()) > 0) {
      // The network in one line (every weight is in the JSON report and the file).
      if (p.name.rfind("residual_w2_", 0) == 0) off = off && p.fixed && p.value == 0.0;
      if (IsResidualWeight(p.name)) {
        ++weights;
        sum_sq += p.value * p.value;
        largest = std::max(largest, std::fabs(p.value));
      }
      continue;
    }
    const auto [lo, hi] = GreyboxInterval(m, k);
    const double sd = k < m.estimate().std_dev.size() ? m.estimate().std_dev[k] : NAN;
    const std::string interval =
        std::isfinite(lo) ? fmt::format("[{:.6g}, {:.6g}]", lo, hi) : std::string("-");
    const bool at_bound = !p.fixed && (p.value <= p.lower || p.value >= p.upper);
    s += fmt::format("  {:<30} {:>12.6g} {:>11} {:>25}  {}{}\n", p.name, p.value,
                     p.fixed             ? std::string("fixed")
                     : std::isfinite(sd) ? fmt::format("{:.3g}", sd)
                                         : std::string("-"),
                     interval, p.unit, at_bound ? "  (at its bound)" : "");
  }
  if (weights > 0 && off)
    s += fmt::format("  residual network: {} tanh units, off (its output weights fixed at 0)\n",
                     HybridUnits(m.structure()));
  else if (weights > 0)
    s += fmt::format(
        "  residual network: {} tanh units, {} weights (rms {:.3g}, largest |w| {:.3g}), "
        "scales fixed from the grey box's free run\n",
        HybridUnits(m.structure()), weights, std::sqrt(sum_sq / weights), largest);
  return s;
}

nlohmann::json SummaryJson(const GreyboxModel& model, const GreyboxFitSummary& summary,
                           const OptionValues& o) {
  const std::string init = o.Text("init");
  return {{"structure", "greybox"},
          {"greybox", model.structure().name()},
          {"description", model.Describe()},
          {"parameters", model.num_free()},
          {"sample_time_s", model.sample_time_s()},
          {"substeps", model.substeps()},
          {"initial_states", ToString(model.initial_states())},
          {"starts", o.Int("starts")},
          {"init", init.empty() ? nlohmann::json(nullptr) : nlohmann::json(init)},
          {"best_start", summary.best_start},
          {"seed", static_cast<std::uint64_t>(o.Int64("seed"))},
          {"termination", summary.lm.termination},
          {"iterations", summary.lm.iterations},
          {"stages", summary.stages},
          {"interrupted", summary.lm.interrupted},
          {"covariance", model.estimate().covariance},
          {"noise_variance", model.estimate().noise_variance},
          {"degrees_of_freedom", model.estimate().degrees_of_freedom},
          {"estimates", ParametersJson(model)}};
}

std::string DetailsText(const GreyboxModel& model, const GreyboxFitSummary& summary, int starts) {
  std::string s = model.Describe() + "\n";
  if (starts > 1)
    s += fmt::format("  start {} of {} kept (the lowest estimation cost)\n", summary.best_start,
                     starts);
  for (const auto& stage : summary.stages) s += fmt::format("  {}\n", stage);
  s += ParameterTable(model);
  s += fmt::format(
      "  intervals: {} (noise variance of the weighted residuals {:.4g}, {} degrees of "
      "freedom)\n",
      model.estimate().covariance, model.estimate().noise_variance,
      model.estimate().degrees_of_freedom);
  return s;
}

/// The structure to fit: --structure (else init's); with --residual-units
/// the hybrid of its grey box with that many units (0: the grey box).
std::shared_ptr<const GreyboxStructure> StructureOf(const OptionValues& o,
                                                    const std::optional<GreyboxModel>& init) {
  std::string structure_name = o.Text("structure");
  if (structure_name.empty() && init) structure_name = init->structure().name();
  if (structure_name.empty())
    throw InputError(fmt::format("{}: give one of {} with {} greybox", o.Where("structure"),
                                 GreyboxStructureList(), o.Where("model")));
  auto structure = GreyboxStructureNamed(structure_name, o.Where("structure"));
  if (!o.given("residual-units")) return structure;
  const int units = o.Int("residual-units");
  const auto base = HybridBase(*structure);
  if (base && o.given("structure") && HybridUnits(*structure) != units)
    throw InputError(fmt::format("{} {}: {} has {} residual units, {} says {}",
                                 o.Where("structure"), structure_name, structure_name,
                                 HybridUnits(*structure), o.Where("residual-units"), units));
  const auto grey = base ? base : structure;
  return units > 0 ? HybridStructure(grey, units, o.Where("residual-units")) : grey;
}

/// The model to fit and how it starts.
struct Start {
  GreyboxModel model;
  bool init = false;     ///< from a saved model
  bool network = false;  ///< a hybrid whose network (scales, weights) comes from that model
};

/// The model to fit: the structure at the data's sample time, from init's
/// values where given, with fix / free / set on top. A hybrid's network starts
/// from the seed's draw unless init is a model of the same hybrid.
Start StartModel(const OptionValues& o, const Dataset& est) {
  std::optional<GreyboxModel> init;
  const std::string init_path = o.Text("init");
  if (!init_path.empty()) init = LoadGreyboxModel(init_path);
  Start s{GreyboxModel(StructureOf(o, init), est.sample_time_s(), est.inputs(), est.outputs(),
                       o.given("substeps") ? o.Int("substeps") : 0),
          init.has_value(), false};
  GreyboxModel& model = s.model;
  model.set_initial_states(ParseInitialStates(o.Text("initial-state"), o.Where("initial-state")));
  if (HybridUnits(model.structure()) > 0)
    InitialiseHybridWeights(model, static_cast<std::uint64_t>(o.Int64("seed")));
  if (init) {
    ApplyInitModel(model, *init, o.Where("init") + " " + init_path);
    s.network = HybridUnits(init->structure()) > 0;
  }
  ApplyParameterOptions(model, o);
  return s;
}

/// The grey-box stage, the check and the network of a hybrid in the report.
void AddHybridReport(FamilyFit& out, const HybridFitSummary& h, int units, int starts) {
  out.summary["residual_units"] = units;
  out.summary["residual_prior"] = h.prior;
  out.summary["residual_penalty"] = h.penalty;
  out.summary["residual_draws"] = h.draws;
  out.summary["residual_network"] = h.network;
  std::string head;
  if (h.head_samples > 0) {
    nlohmann::json draws = nlohmann::json::array();
    std::string scores;
    for (double r : h.tail_rmse_hybrid) {
      draws.push_back(Number(r));
      scores += fmt::format("{}{:.4g}", scores.empty() ? "" : ", ", r);
    }
    out.summary["residual_check"] = {{"head_samples", h.head_samples},
                                     {"tail_samples", h.tail_samples},
                                     {"tail_rmse_greybox", Number(h.tail_rmse_greybox)},
                                     {"tail_rmse_hybrid", draws}};
    head += fmt::format(
        "  check on the held-out tails ({} samples; fitted on the first {}): weighted free-run "
        "RMSE grey box {:.4g}, hybrid {}\n",
        h.tail_samples, h.head_samples, h.tail_rmse_greybox, scores);
  }
  head += h.network ? fmt::format(
                          "  residual network: prior {:g} on its weights, L2 penalty "
                          "{:.4g}, best of {} draws\n",
                          h.prior, h.penalty, h.draws)
                    : std::string(
                          "  residual network off (the grey box predicted the tails "
                          "better): its weights fixed, the output weights at 0\n");
  if (h.greybox_fitted) {
    out.summary["greybox_stage"] = {{"best_start", h.greybox.best_start},
                                    {"termination", h.greybox.lm.termination},
                                    {"iterations", h.greybox.lm.iterations},
                                    {"final_cost", h.greybox.lm.final_cost},
                                    {"stages", h.greybox.stages}};
    head += "  the grey box alone first";
    if (starts > 1) head += fmt::format(" (start {} of {} kept)", h.greybox.best_start, starts);
    head += ":\n";
    for (const auto& stage : h.greybox.stages) head += fmt::format("    {}\n", stage);
    head += h.network ? "  then jointly with the network:\n" : "  then with the network off:\n";
  }
  const auto eol = out.details.find('\n');
  out.details.insert(eol == std::string::npos ? out.details.size() : eol + 1, head);
}

class Greybox final : public ModelFamily {
 public:
  std::string name() const override { return "greybox"; }
  std::string summary() const override {
    return "a physical ODE with named parameters (" + GreyboxStructureList() +
           "), fitted by simulation error";
  }
  std::vector<IdentifyOption> options() const override { return GreyboxRows(); }
  std::vector<std::string> file_structures() const override { return {"greybox"}; }
  std::vector<Choices> choices() const override {
    Choices c{"Grey-box structures", "structure", {}};
    for (const auto& g : GreyboxStructures()) c.rows.emplace_back(g->name(), g->summary());
    return {c};
  }
  std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                            const std::string& where) const override {
    return std::make_unique<GreyboxIdentified>(GreyboxFromJson(j, where));
  }
  void CheckOptions(const OptionValues& o) const override {
    ParseInitialStates(o.Text("initial-state"), o.Where("initial-state"));
  }
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override {
    Start start = StartModel(o, r.data.estimation);
    GreyboxModel& model = start.model;
    GreyboxFitOptions fit;
    fit.windows = o.IntList("window");
    fit.starts = o.Int("starts");
    fit.seed = static_cast<std::uint64_t>(o.Int64("seed"));
    fit.lm.max_iterations = o.Int("max-iterations");
    fit.lm.threads = o.Int("threads");
    fit.lm.interrupt = r.interrupt;
    fit.lm.progress = r.progress;
    std::optional<HybridFitSummary> hybrid;
    GreyboxFitSummary summary;
    if (HybridUnits(model.structure()) > 0) {
      HybridFitOptions h;
      h.fit = fit;
      h.prior = o.Number("residual-prior");
      h.tail = o.Number("residual-tail");
      h.draws = o.Int("residual-draws");
      h.fit_greybox = !start.init;
      h.network_given = start.network;
      hybrid = FitHybrid(model, r.data.estimation, h);
      summary = hybrid->joint;
      fit.starts = 1;
    } else {
      for (const char* name : {"residual-prior", "residual-tail", "residual-draws"})
        if (o.given(name))
          throw InputError(fmt::format("{}: only for a hybrid (give {} N)", o.Where(name),
                                       o.Where("residual-units")));
      summary = FitGreybox(model, r.data.estimation, fit);
    }
    FamilyFit out;
    out.summary = SummaryJson(model, summary, o);
    out.details = DetailsText(model, summary, fit.starts);
    if (hybrid) AddHybridReport(out, *hybrid, HybridUnits(model.structure()), o.Int("starts"));
    out.file_summary = out.summary;
    // The estimation data starts where the fit started it (its estimated state
    // with initial states "fit"); unseen data from its first sample.
    out.estimation_start = EvaluationStart::kEstimated;
    out.interrupted = summary.lm.interrupted;
    out.model = std::make_unique<GreyboxIdentified>(std::move(model));
    return out;
  }
};

}  // namespace

std::shared_ptr<const ModelFamily> GreyboxFamily() { return std::make_shared<Greybox>(); }

}  // namespace ugv
