#include "ugv/sysid/narx/narx_family.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "ugv/core/error.h"
#include "ugv/core/text.h"
#include "ugv/sysid/auto_select.h"
#include "ugv/sysid/model_choice.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"
#include "ugv/sysid/narx/order_selection.h"
#include "ugv/sysid/polynomial/polynomial.h"
#include "ugv/sysid/polynomial/polynomial_search.h"
#include "ugv/sysid/ss/ss_family.h"

namespace ugv {

// ---- the model

std::unique_ptr<IdentifiedModel> NarxIdentified::Clone() const {
  return std::make_unique<NarxIdentified>(model_);
}

std::string NarxIdentified::structure() const {
  return model_.structure() == ModelStructure::kArx ? "arx" : "narx";
}

ModelRuns NarxIdentified::Run(const Experiment& x) const {
  return {model_.Predict(x.u, x.y), model_.Simulate(x.u, x.y.topRows(model_.layout().max_lag()))};
}

DatasetMetrics NarxIdentified::Evaluate(const Dataset& data, EvaluationStart) const {
  return EvaluateModel(model_, data, /*score_held_inputs=*/true);
}

std::vector<ResidualSegment> NarxIdentified::ResidualSegments(const Dataset& data,
                                                              EvaluationStart) const {
  return OneStepResiduals(model_, data);
}

nlohmann::json NarxIdentified::ToJson(const nlohmann::json& provenance) const {
  return ModelToJson(model_, provenance);
}

std::unique_ptr<PlantModel> NarxIdentified::MakePlant() const {
  return std::make_unique<ModelPlant>(model_);
}

namespace {

using Type = IdentifyOption::Type;

// ---- options

std::vector<IdentifyOption> OrderRows() {
  return {IdentifyOption::Text("na", "Output orders: one value or ny*ny values, row-major"),
          IdentifyOption::Text("nb", "Input orders: one value or ny*nu values, row-major"),
          IdentifyOption::Text("nk", "Input delays: one value or ny*nu values, row-major"),
          IdentifyOption::Flag("no-output-limits",
                               "Do not saturate the model output at the estimation output range")};
}

IdentifyOption NoInterceptRow() {
  return IdentifyOption::Flag("no-intercept", "ARX without an intercept (as MATLAB arx)");
}

IdentifyOption MaxUnitsRow() {
  return IdentifyOption::Int("max-units", "Bound of the unit-count search", "60", 1, 2000);
}

std::vector<IdentifyOption> NarxOnlyRows() {
  const double inf = std::numeric_limits<double>::infinity();
  using O = IdentifyOption;
  std::vector<IdentifyOption> rows = {
      O::Text("nonlinearity", NonlinearityTypeList() + " (default: wavenet)", "wavenet"),
      O::Int("degree", "Polynomial degree (polynomial)", "2", 1, 5),
      O::Text("criterion", "Number of polynomial terms by aic, bic, fpe or lilc", "bic"),
      O::Int("max-terms", "Largest number of polynomial terms", "40", 1, 1000),
      O::Number("forgetting",
                "Forgetting factor of the polynomial least squares, (0, 1] (1: ordinary)", "1",
                1e-6, 1.0),
      O::IntList("window",
                 "Simulation-error windows per stage, samples N[,N] (0: whole experiments; "
                 "default: 256 (or 4 max_lag), x4 per stage, then whole experiments)",
                 0, inf),
      O::IntList("units", "Units N[,N] per output (default: chosen on held-out estimation data)",
                 -inf, inf),
      O::Text("preset", "thesis: na=[1 0;0 1] nb=[2 2;2 2] nk=[1 0;0 1], wavenet 77/87 units"),
      O::Text("focus", "prediction or simulation (default: prediction)", "prediction"),
  };
  for (IdentifyOption& r : rows) r.selects = true;
  return rows;
}

// ---- the fit's settings from the options

struct NarxSetup {
  NarxFitOptions fit;
  OrderSearch search;
};

void SetOrders(const OptionValues& o, const Dataset& est, OrderSearch& search) {
  const int ny = est.ny(), nu = est.nu();
  auto matrix = [&](const char* name, int rows, int cols) {
    return ParseOrderMatrix(ParseIntList(o.Text(name), o.Where(name)), rows, cols, o.Where(name));
  };
  if (o.given("na")) search.na = matrix("na", ny, ny);
  if (o.given("nb")) search.nb = matrix("nb", ny, nu);
  if (o.given("nk")) search.nk = matrix("nk", ny, nu);
  // Lags that leave the data nothing to fit are a mistake in the options, not in the data.
  int lag = 0;
  if (search.na) lag = std::max(lag, search.na->maxCoeff());
  if (search.nb)
    lag = std::max(lag, search.nb->maxCoeff() + (search.nk ? search.nk->maxCoeff() : 1));
  Eigen::Index longest = 0;
  for (const auto& e : est.experiments()) longest = std::max(longest, e.samples());
  if (2 * static_cast<Eigen::Index>(lag) >= longest)
    throw InputError(
        fmt::format("{}/{}/{}: a lag of {} samples leaves too few samples to fit: the longest "
                    "estimation experiment has {} (lags must stay below half of it)",
                    o.Where("na"), o.Where("nb"), o.Where("nk"), lag, longest));
}

// The thesis preset: its orders and unit counts where not given.
void ApplyPreset(const OptionValues& o, const Dataset& est, NarxSetup& s) {
  if (o.Text("preset") != "thesis") return;
  if (est.ny() != 2 || est.nu() != 2)
    throw InputError(fmt::format("{} thesis needs 2 inputs and 2 outputs, the data has {} and {}",
                                 o.Where("preset"), est.nu(), est.ny()));
  const NarxOrders t = NarxOrders::ThesisPreset();
  if (!s.search.na) s.search.na = t.na;
  if (!s.search.nb) s.search.nb = t.nb;
  if (!s.search.nk) s.search.nk = t.nk;
  if (!o.given("units")) s.fit.units = {77, 87};
}

NarxSetup Setup(const OptionValues& o, const IdentifyRequest& r) {
  const Dataset& est = r.data.estimation;
  NarxSetup s;
  s.fit.seed = static_cast<std::uint64_t>(o.Int64("seed"));
  s.fit.max_iterations = o.Int("max-iterations");
  s.fit.threads = o.Int("threads");
  s.fit.interrupt = r.interrupt;
  s.fit.progress = r.progress;
  s.fit.output_limits = !o.Flag("no-output-limits");
  if (o.declares("max-units")) s.fit.max_units = o.Int("max-units");
  s.search.arx.intercept = !(o.declares("no-intercept") && o.Flag("no-intercept"));
  s.search.arx.output_limits = s.fit.output_limits;
  if (o.declares("nonlinearity")) {
    s.fit.nonlinearity = ParseNonlinearityType(o.Text("nonlinearity"), o.Where("nonlinearity"));
    s.fit.focus = ParseFocus(o.Text("focus"), o.Where("focus"));
    s.fit.polynomial.degree = o.Int("degree");
    s.fit.polynomial.criterion =
        ParseInformationCriterion(o.Text("criterion"), o.Where("criterion"));
    s.fit.polynomial.max_terms = o.Int("max-terms");
    s.fit.polynomial.forgetting = o.Number("forgetting");
    s.fit.windows = o.IntList("window");
    s.fit.units = o.IntList("units");
  }
  SetOrders(o, est, s.search);
  if (o.declares("preset")) ApplyPreset(o, est, s);
  return s;
}

// ---- the report

/// Terms and coefficients of polynomial maps, readable ("y(t-1)*u(t-2)").
nlohmann::json PolynomialTerms(const NarxModel& m) {
  nlohmann::json all = nlohmann::json::array();
  for (int i = 0; i < m.ny(); ++i) {
    const auto* p = dynamic_cast<const PolynomialMap*>(&m.map(i));
    if (!p) return nullptr;
    const auto names = m.layout().Names(i, m.inputs(), m.outputs());
    nlohmann::json terms = nlohmann::json::array();
    for (std::size_t k = 0; k < p->terms().size(); ++k)
      terms.push_back({{"term", PolynomialMap::TermName(p->terms()[k], names)},
                       {"coefficient", p->parameters()[static_cast<Eigen::Index>(k)]}});
    all.push_back(terms);
  }
  return all;
}

/// What a NARX-kind fit produced, for its report.
struct NarxOutcome {
  NarxModel model;
  NarxFitOptions fit;  ///< the final options (the polynomial choice, the auto winner's)
  FitSummary summary;
  std::vector<OrderScore> order_table;
  std::optional<ModelChoiceResult> choice;  ///< the automatic choice's table
  std::string family;                       ///< the automatic choice's winner
};

nlohmann::json SummaryJson(const NarxOutcome& r, const NarxSetup& s, std::uint64_t seed) {
  const NarxModel& model = r.model;
  const bool narx = model.structure() == ModelStructure::kNarx;
  nlohmann::json j = {{"structure", narx ? "narx" : "arx"},
                      {"description", model.Describe()},
                      {"orders", OrdersToJson(model.orders())},
                      {"parameters", model.num_parameters()},
                      {"sample_time_s", model.sample_time_s()}};
  if (!narx) j["intercept"] = s.search.arx.intercept;
  if (narx) {
    j["nonlinearity"] = ToString(r.fit.nonlinearity);
    j["units"] = r.summary.units;
    j["focus"] = ToString(r.fit.focus);
    j["seed"] = seed;
    j["termination"] = r.summary.termination;
    j["iterations"] = r.summary.iterations;
    j["interrupted"] = r.summary.interrupted;
    j["divergence_guard"] = r.summary.guard;
    if (r.fit.nonlinearity == NonlinearityType::kPolynomial) {
      j["degree"] = r.fit.polynomial.degree;
      j["criterion"] = ToString(r.fit.polynomial.criterion);
      j["terms"] = PolynomialTerms(model);
    }
  }
  if (!r.order_table.empty()) {
    nlohmann::json t = nlohmann::json::array();
    for (const auto& o : r.order_table)
      t.push_back({{"orders", OrdersToJson(o.orders)}, {"holdout_fit_pct", o.holdout_fit_pct}});
    j["order_search"] = t;
  }
  if (r.choice) {
    j["auto"] = ModelChoiceJson(*r.choice);
    j["family"] = r.family;
  }
  return j;
}

std::string AutoTableText(const NarxOutcome& r) {
  return r.choice ? FormatModelChoice(*r.choice) : std::string();
}

std::string DetailsText(const NarxOutcome& r, const nlohmann::json& summary) {
  const NarxModel& model = r.model;
  const FitSummary& f = r.summary;
  std::string s = AutoTableText(r) + model.Describe() + "\n";
  if (summary.contains("terms") && summary["terms"].is_array())
    for (int i = 0; i < model.ny(); ++i) {
      std::string eq;
      for (const auto& t : summary["terms"][static_cast<std::size_t>(i)])
        eq += fmt::format(" {:+.6g}*{}", t["coefficient"].get<double>(),
                          t["term"].get<std::string>());
      s += fmt::format("  {}(t) ={}\n", model.outputs()[static_cast<std::size_t>(i)].name, eq);
    }
  if (model.structure() == ModelStructure::kNarx)
    for (std::size_t g = 0; g < f.termination.size() && g < f.iterations.size() &&
                            g < f.initial_cost.size() && g < f.final_cost.size();
         ++g) {
      if (f.iterations[g] == 0 && f.interrupted)
        s += fmt::format("  refinement {}: not run (interrupted)\n", g + 1);
      else
        s += fmt::format("  refinement {}: {} iterations, cost {:.6g} -> {:.6g}: {}\n", g + 1,
                         f.iterations[g], f.initial_cost[g], f.final_cost[g], f.termination[g]);
    }
  for (const auto& g : f.guard) s += fmt::format("  divergence guard: {}\n", g);
  if (f.interrupted) s += "  interrupted: saved the best model so far\n";
  return s;
}

FamilyFit Finish(NarxOutcome r, const NarxSetup& s, const OptionValues& o) {
  FamilyFit out;
  out.summary = SummaryJson(r, s, static_cast<std::uint64_t>(o.Int64("seed")));
  out.details = DetailsText(r, out.summary);
  // Timing differs between runs; it stays out of the file so that the same
  // command and seed reproduce the file byte for byte.
  out.file_summary = out.summary;
  if (r.choice) out.file_summary["auto"] = ModelChoiceJson(*r.choice, /*timings=*/false);
  out.interrupted = r.summary.interrupted;
  out.model = std::make_unique<NarxIdentified>(std::move(r.model));
  return out;
}

void Note(const IdentifyRequest& r, const char* text) {
  if (r.status) r.status(text);
}

// ---- the families

std::unique_ptr<IdentifiedModel> NarxFromJson(const nlohmann::json& j, const std::string& where) {
  return std::make_unique<NarxIdentified>(ModelFromJson(j, where));
}

class Arx final : public ModelFamily {
 public:
  std::string name() const override { return "arx"; }
  std::string summary() const override { return "linear ARX by least squares"; }
  std::vector<IdentifyOption> options() const override {
    std::vector<IdentifyOption> rows = OrderRows();
    rows.push_back(NoInterceptRow());
    return rows;
  }
  std::vector<std::string> file_structures() const override { return {"arx"}; }
  std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                            const std::string& where) const override {
    return NarxFromJson(j, where);
  }
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override {
    const Dataset& est = r.data.estimation;
    const NarxSetup s = Setup(o, r);
    NarxOutcome out;
    out.fit = s.fit;
    NarxOrders orders;
    if (s.search.na && s.search.nb && s.search.nk) {
      orders = {*s.search.na, *s.search.nb, *s.search.nk};
    } else {
      Note(r, "choosing orders on held-out estimation data...");
      orders = SelectOrders(est, ModelStructure::kArx, s.fit, s.search, &out.order_table);
    }
    out.model = FitArx(est, orders, s.search.arx);
    return Finish(std::move(out), s, o);
  }
};

class Narx final : public ModelFamily {
 public:
  std::string name() const override { return "narx"; }
  std::string summary() const override {
    return "NARX of one nonlinearity (" + NonlinearityTypeList() + ")";
  }
  std::vector<IdentifyOption> options() const override {
    std::vector<IdentifyOption> rows = OrderRows();
    rows.push_back(MaxUnitsRow());
    for (IdentifyOption& r : NarxOnlyRows()) rows.push_back(r);
    return rows;
  }
  std::vector<std::string> file_structures() const override { return {"narx"}; }
  std::vector<Choices> choices() const override {
    Choices c{"Nonlinearities", "nonlinearity", {}};
    for (NonlinearityType t : AllNonlinearityTypes())
      c.rows.emplace_back(ToString(t), KindOf(t).summary());
    return {c};
  }
  std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                            const std::string& where) const override {
    return NarxFromJson(j, where);
  }
  void CheckOptions(const OptionValues& o) const override {
    const std::string preset = o.Text("preset");
    if (!preset.empty() && preset != "thesis")
      throw InputError(
          fmt::format("{}: '{}' is unknown (presets: thesis)", o.Where("preset"), preset));
    if (!preset.empty() && o.given("nonlinearity") && o.Text("nonlinearity") != "wavenet")
      throw InputError(fmt::format("{} thesis uses wavenet; drop {}", o.Where("preset"),
                                   o.Where("nonlinearity")));
    ParseNonlinearityType(o.Text("nonlinearity"), o.Where("nonlinearity"));
    ParseFocus(o.Text("focus"), o.Where("focus"));
    ParseInformationCriterion(o.Text("criterion"), o.Where("criterion"));
  }
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override;
};

FamilyFit Narx::Fit(const OptionValues& o, const IdentifyRequest& r) const {
  const Dataset& est = r.data.estimation;
  NarxSetup s = Setup(o, r);
  // The unit counts are checked before any fitting, so that the message names the option.
  if (KindOf(s.fit.nonlinearity).has_units()) CheckUnits(s.fit.units, est.ny(), o.Where("units"));
  NarxOutcome out;
  out.fit = s.fit;
  const OrderSearch& search = s.search;
  const bool all_orders = search.na && search.nb && search.nk;
  if (s.fit.nonlinearity == NonlinearityType::kPolynomial && !(all_orders && o.given("degree"))) {
    // Degree, lags, terms, forgetting and focus chosen on held-out estimation data.
    Note(r, "choosing the polynomial structure on held-out data...");
    PolynomialSearch ps;
    if (o.given("degree")) ps.min_degree = ps.max_degree = s.fit.polynomial.degree;
    if (o.given("forgetting")) ps.forgetting = {s.fit.polynomial.forgetting};
    // A given focus restricts the candidates to least squares (prediction)
    // or simulation-error refinement (simulation).
    if (o.given("focus")) {
      ps.least_squares_pool = s.fit.focus == Focus::kPrediction;
      ps.simulation_pool = s.fit.focus == Focus::kSimulation;
    }
    const PolynomialChoice c = ChoosePolynomial(est, s.fit, search, ps);
    out.fit = PolynomialFitOptions(s.fit, c);
    out.model = FitPolynomialChoice(est, c, s.fit, &out.summary);
    return Finish(std::move(out), s, o);
  }
  NarxOrders orders;
  if (all_orders) {
    orders = {*search.na, *search.nb, *search.nk};
  } else {
    Note(r, "choosing orders on held-out estimation data...");
    orders = SelectOrders(est, ModelStructure::kNarx, s.fit, search, &out.order_table);
  }
  out.model = FitNarx(est, orders, s.fit, &out.summary);
  return Finish(std::move(out), s, o);
}

// The automatic choice's held-out blocks (model_choice.h): up to 3, none
// shorter than 100 samples.
constexpr int kAutoBlocks = 3;
constexpr Eigen::Index kAutoMinBlockSamples = 100;

class Auto final : public ModelFamily {
 public:
  std::string name() const override { return "auto"; }
  std::string summary() const override {
    return "the automatic choice: ARX, polynomial, sigmoid and wavelet NARX and the neural state "
           "space scored on held-out blocks of the estimation data, the simplest of those that "
           "score "
           "alike the best refitted";
  }
  std::vector<IdentifyOption> options() const override {
    std::vector<IdentifyOption> rows = OrderRows();
    rows.push_back(NoInterceptRow());
    rows.push_back(MaxUnitsRow());
    return rows;
  }
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override;
};

/// The candidates: every NARX family's structure, chosen on the head / tail
/// split as the family chooses alone, and the neural state space at its defaults.
std::vector<ModelCandidate> AutoCandidates(const std::vector<FamilyScore>& table,
                                           const std::vector<FamilyChoice>& choices,
                                           const OrderSearch& search, const SsFitOptions& ss) {
  std::vector<ModelCandidate> c;
  for (std::size_t i = 0; i < table.size() && i < choices.size(); ++i) {
    if (!table[i].error.empty() || !std::isfinite(table[i].holdout_fit_pct)) continue;
    c.push_back(
        {table[i].family, table[i].description, table[i].holdout_fit_pct,
         [choice = choices[i], search](const Dataset& d) -> std::unique_ptr<IdentifiedModel> {
           return std::make_unique<NarxIdentified>(FitChosen(d, choice, search));
         }});
  }
  SsFitOptions block = ss;
  block.starts = 1, block.progress = {};  // one start per block: the score, not the model
  c.push_back({"ss", fmt::format("neural state space, {} states", ss.shape.nx),
               std::numeric_limits<double>::quiet_NaN(),
               [block](const Dataset& d) -> std::unique_ptr<IdentifiedModel> {
                 return std::make_unique<SsIdentified>(FitSsModel(d, block, nullptr));
               }});
  return c;
}

/// Families whose structure search failed, as refused rows of the table.
void AddFailedFamilies(const std::vector<FamilyScore>& table, ModelChoiceResult& choice) {
  for (const FamilyScore& f : table)
    if (!f.error.empty() || !std::isfinite(f.holdout_fit_pct)) {
      CandidateScore s;
      s.family = f.family, s.description = f.description;
      s.score = s.spread = s.ratio = std::numeric_limits<double>::quiet_NaN();
      s.refused = f.error.empty() ? "free run diverged in the structure search" : f.error;
      choice.rows.push_back(s);
    }
}

FamilyFit Auto::Fit(const OptionValues& o, const IdentifyRequest& r) const {
  const NarxSetup s = Setup(o, r);
  const Dataset& est = r.data.estimation;
  Note(r, "automatic model choice: each family's structure on held-out estimation data...");
  OrderSearch search = s.search;
  search.holdout_fraction = 0.25;
  std::vector<FamilyScore> table;
  int best = -1;
  const std::vector<FamilyChoice> choices =
      ChooseFamilyStructures(est, DefaultFamilies(s.fit), search, &table, &best);
  const SsFitOptions ss = SsDefaultFitOptions(o, r);
  ModelChoiceResult choice =
      ChooseModel(AutoCandidates(table, choices, search, ss),
                  MakeHeldOutBlocks(est, kAutoBlocks, kAutoMinBlockSamples), r.interrupt, r.status);
  AddFailedFamilies(table, choice);
  const std::string winner = choice.rows[static_cast<std::size_t>(choice.chosen)].family;
  if (winner == "ss") {
    Note(r, "fitting the chosen neural state space on all estimation data...");
    SsFitSummary summary;
    SsModel model = FitSsModel(est, ss, &summary);
    FamilyFit f = SsFamilyFit(std::move(model), summary, ss);
    f.summary["auto"] = ModelChoiceJson(choice), f.summary["family"] = winner;
    f.file_summary["auto"] = ModelChoiceJson(choice, false), f.file_summary["family"] = winner;
    f.details = FormatModelChoice(choice) + f.details;
    return f;
  }
  std::size_t k = 0;
  while (table[k].family != winner) ++k;
  NarxOutcome out;
  out.model = FitChosen(est, choices[k], search, &out.summary);
  out.fit = choices[k].family.fit;
  out.family = winner;
  out.choice = std::move(choice);
  return Finish(std::move(out), s, o);
}

}  // namespace

std::shared_ptr<const ModelFamily> ArxFamily() { return std::make_shared<Arx>(); }
std::shared_ptr<const ModelFamily> NarxFamily() { return std::make_shared<Narx>(); }
std::shared_ptr<const ModelFamily> AutoFamily() { return std::make_shared<Auto>(); }

}  // namespace ugv
