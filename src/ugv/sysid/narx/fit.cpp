#include "ugv/sysid/narx/fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "ugv/core/error.h"
#include "ugv/core/parallel.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/narx/network_init.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"
#include "ugv/sysid/narx/scaling.h"

namespace ugv {

Focus ParseFocus(const std::string& text, const std::string& where) {
  if (text == "prediction") return Focus::kPrediction;
  if (text == "simulation") return Focus::kSimulation;
  throw InputError(fmt::format("{}: '{}' is not one of prediction, simulation", where, text));
}

void CheckUnits(const std::vector<int>& units, int ny, const std::string& where) {
  if (units.size() > 1 && units.size() != static_cast<std::size_t>(ny))
    throw InputError(
        fmt::format("{}: give one count or one per output ({}), got {}", where, ny, units.size()));
  for (int u : units)
    if (u < -1 || u > 2000) throw InputError(fmt::format("{}: {} is outside 0 .. 2000", where, u));
}

std::string ToString(Focus f) { return f == Focus::kPrediction ? "prediction" : "simulation"; }

bool NarxFitOptions::IsValid(std::string* error) const {
  std::string why;
  for (int u : units)
    if (u < -1 || u > 2000) why = fmt::format("units: {} is outside 0 .. 2000", u);
  for (int w : windows)
    if (w < 0) why = fmt::format("windows: {} must be >= 0 (0: whole experiments)", w);
  if (max_iterations < 0) why = "maximum iterations must be >= 0";
  if (!(holdout_fraction > 0.0 && holdout_fraction < 1.0))
    why = "the hold-out fraction must be in (0, 1)";
  if (max_units < 1) why = fmt::format("max_units: {} must be >= 1", max_units);
  if (max_candidates < 1) why = fmt::format("max_candidates: {} must be >= 1", max_candidates);
  if (patience < 1) why = fmt::format("patience: {} must be >= 1", patience);
  if (threads < 1) why = fmt::format("threads: {} must be >= 1", threads);
  if (polynomial.degree < 1 || polynomial.degree > 5)
    why = fmt::format("polynomial degree: {} is outside 1 .. 5", polynomial.degree);
  if (polynomial.max_terms < 1 || polynomial.terms < 0)
    why = "polynomial terms: at least one term, and a kept count >= 0";
  if (!(polynomial.forgetting > 0.0 && polynomial.forgetting <= 1.0))
    why = fmt::format("forgetting factor: {} is outside (0, 1]", polynomial.forgetting);
  if (!why.empty() && error) *error = why;
  return why.empty();
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const std::string& OutputName(const Dataset& d, int i) {
  return d.outputs()[static_cast<std::size_t>(i)].name;
}

void CheckSamples(const Dataset& d, int output, Eigen::Index rows, Eigen::Index params) {
  if (rows < std::max<Eigen::Index>(params, 2))
    throw InputError(fmt::format(
        "too few samples: output '{}' has {} usable samples (after the initial lags of each "
        "experiment) for {} parameters",
        OutputName(d, output), rows, params));
}

bool Interrupted(const std::atomic<bool>* f) { return f && f->load(); }

/// Outputs that feed each other's regressors (connected through na), which a
/// simulation-focus refinement must treat together.
std::vector<std::vector<int>> FeedbackGroups(const NarxOrders& o) {
  const int ny = o.ny();
  std::vector<int> parent(static_cast<std::size_t>(ny));
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int a) {
    return parent[static_cast<std::size_t>(a)] == a
               ? a
               : parent[static_cast<std::size_t>(a)] = find(parent[static_cast<std::size_t>(a)]);
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < ny; ++j)
      if (o.na(i, j) > 0) parent[static_cast<std::size_t>(find(i))] = find(j);
  std::map<int, std::vector<int>> groups;
  for (int i = 0; i < ny; ++i) groups[find(i)].push_back(i);
  std::vector<std::vector<int>> out;
  for (auto& [root, g] : groups) out.push_back(g);
  return out;
}

std::vector<int> AllOutputs(int ny) {
  std::vector<int> v(static_cast<std::size_t>(ny));
  std::iota(v.begin(), v.end(), 0);
  return v;
}

RefineOptions LmOptions(const NarxFitOptions& o, int threads) {
  return {o.max_iterations, threads, o.interrupt, o.progress};
}

/// The whole NARX procedure on scaled data. `units` holds -1 where the count
/// is to be chosen.
NarxModel FitScaled(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                    std::vector<int> units, FitSummary* summary);

/// Focus simulation with unknown counts: one count for all outputs, chosen by
/// fitting with the full options on the head of each estimation experiment
/// and simulating its held-out tail (free-run behaviour is what this focus is
/// for; one-step scores predict it poorly).
UnitChoice ChooseUnitsBySimulation(const Dataset& est, const NarxOrders& orders,
                                   const NarxFitOptions& options) {
  const auto [fit, hold] = est.SplitByFraction(1.0 - options.holdout_fraction);
  const OutputEnvelope env = OutputEnvelope::Around(est);
  double best_score = kInf;
  int best_units = 0, worse = 0;
  UnitChoice choice;
  choice.holdout_fit_pct = std::numeric_limits<double>::quiet_NaN();  // until a trial is bounded
  for (int k : {0, 1, 2, 3, 5, 8, 12, 20, 30, 45, 60, 90, 120}) {
    if (k > options.max_units || Interrupted(options.interrupt)) break;
    NarxFitOptions trial = options;
    trial.progress = nullptr;
    // Trials rank unit counts; a short search per stage ranks them as well
    // as a long one at a fraction of the cost (the final fit uses the full count).
    trial.max_iterations = std::min(options.max_iterations, 10);
    double score = kInf;
    double fit_pct = 0.0;
    try {
      const NarxModel m = FitScaled(fit, orders, trial, std::vector<int>(est.ny(), k), nullptr);
      score = FreeRunError(m, hold, AllOutputs(est.ny()), env);
      if (score < best_score)
        for (const auto& o : EvaluateModel(m, hold).outputs)
          fit_pct += o.fit_simulation_pct / est.ny();
    } catch (const InputError&) {
      break;  // too few samples for this many units (larger counts fail too), or no bounded fit
    }
    if (score < best_score) {
      best_score = score;
      best_units = k;
      choice.holdout_fit_pct = fit_pct;
      worse = 0;
    } else if (++worse >= 3) {
      break;  // three larger counts in a row did not help
    }
  }
  choice.units = best_units;
  return choice;
}

NarxModel MakeModel(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                    std::vector<std::unique_ptr<Nonlinearity>> maps) {
  NarxModel m(ModelStructure::kNarx, est.sample_time_s(), est.inputs(), est.outputs(), orders,
              std::move(maps));
  if (options.output_limits) m.set_limits(OutputLimits::RangeOf(est));
  return m;
}

bool Bounded(const NarxModel& m, const Dataset& est, const OutputEnvelope& env) {
  return std::isfinite(FreeRunError(m, est, AllOutputs(m.ny()), env));
}

/// Steps back along the one-step iterates (all outputs at the same index)
/// to the last model whose free run stays bounded; false if none does.
bool StepBack(NarxModel& model, const std::vector<OutputFit>& fits, const Dataset& est,
              const OutputEnvelope& env, FitSummary& s) {
  std::size_t longest = 0;
  for (const auto& f : fits) longest = std::max(longest, f.iterates.size());
  for (std::size_t k = longest; k-- > 0;) {
    for (std::size_t i = 0; i < fits.size(); ++i)
      if (!fits[i].iterates.empty())
        model.mutable_map(static_cast<int>(i))
            .set_parameters(fits[i].iterates[std::min(k, fits[i].iterates.size() - 1)]);
    if (Bounded(model, est, env)) {
      s.guard.push_back(fmt::format(
          "the one-step optimum diverges in free run: kept Levenberg-Marquardt iterate {} of {}", k,
          longest - 1));
      return true;
    }
  }
  return false;
}

NarxModel FitScaled(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                    std::vector<int> units, FitSummary* summary);

// The divergence guard when even the initialisation diverges: fewer units
// (terms) until the free run is bounded, or an InputError at the smallest size.
NarxModel RefitSmaller(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                       const NarxModel& model, FitSummary& s) {
  const NonlinearityKind& kind = KindOf(options.nonlinearity);
  const int ny = est.ny();
  int largest = 0;
  for (int i = 0; i < ny; ++i) largest = std::max(largest, model.map(i).Size());
  if (largest <= kind.smallest_size())
    throw InputError(fmt::format(
        "no bounded model: the free run of the {} model on the estimation data diverges "
        "(leaves 10x the output range) even at its smallest size; try other orders, "
        "the simulation focus or another nonlinearity",
        ToString(options.nonlinearity)));
  NarxFitOptions smaller = options;
  std::vector<int> half(static_cast<std::size_t>(ny), largest / 2);
  const int bound = kind.HalveSize(smaller, largest);
  FitSummary inner;
  NarxModel out = FitScaled(est, orders, smaller, half, &inner);
  s.guard.push_back(fmt::format("{} {} diverge in free run: refitted with at most {}", largest,
                                kind.size_name(), bound));
  for (const auto& g : inner.guard) s.guard.push_back(g);
  return out;
}

// Focus simulation: the free-run refinement of every feedback group, on the
// head of each experiment with early stopping on its tail, then on all data.
void RefineFreeRun(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                   const OutputEnvelope& env, std::vector<std::unique_ptr<Nonlinearity>> initial,
                   NarxModel& model, FitSummary& s) {
  const int ny = est.ny();
  const RegressorLayout layout(orders);
  // The one-step optimum can be a poor (even unstable) start for the
  // free-run search: start from whichever of it and the initialisation
  // simulates the estimation data better.
  const NarxModel init_model = MakeModel(est, orders, options, std::move(initial));
  const std::vector<int> all = AllOutputs(ny);
  if (FreeRunError(init_model, est, all, env) < FreeRunError(model, est, all, env))
    model = init_model;
  const auto [fit, hold] = est.SplitByFraction(1.0 - options.holdout_fraction);
  bool hold_usable = false;
  for (const auto& e : hold.experiments())
    hold_usable = hold_usable || e.samples() > layout.max_lag() + 1;
  SimulationRefineOptions so;
  so.windows = options.windows;
  so.holdout = hold_usable ? &hold : nullptr;
  so.patience = options.patience;
  so.envelope = env;
  const auto groups = FeedbackGroups(orders);
  const int threads = std::max(1, options.threads / static_cast<int>(groups.size()));
  so.lm = LmOptions(options, threads);
  std::vector<RefineResult> results(groups.size());
  const Dataset& train = hold_usable ? fit : est;
  RunParallel(static_cast<int>(groups.size()), options.threads, [&](int g) {
    const auto ug = static_cast<std::size_t>(g);
    results[ug] = RefineSimulation(model, train, groups[ug], so);
    // Then all the data: from the best iterate, as many accepted iterations
    // on whole experiments as the hold-out found useful.
    if (hold_usable && results[ug].best_iteration > 0 && !Interrupted(options.interrupt)) {
      SimulationRefineOptions on_all = so;
      on_all.holdout = nullptr;
      on_all.windows = {0};
      on_all.lm.max_iterations = results[ug].best_iteration;
      on_all.patience = results[ug].best_iteration + 1;
      const RefineResult r2 = RefineSimulation(model, est, groups[ug], on_all);
      results[ug].termination += fmt::format("; then {} iterations on all the data", r2.iterations);
      results[ug].iterations += r2.iterations;
    }
  });
  for (const auto& r : results) {
    s.termination.push_back(r.termination);
    s.iterations.push_back(r.iterations);
    s.initial_cost.push_back(r.initial_cost);
    s.final_cost.push_back(r.final_cost);
  }
}

NarxModel FitScaled(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                    std::vector<int> units, FitSummary* summary) {
  const int ny = est.ny();
  const OutputEnvelope env = OutputEnvelope::Around(est);
  const NonlinearityKind& kind = KindOf(options.nonlinearity);
  FitSummary s;
  if (options.focus == Focus::kSimulation && options.max_iterations > 0 && kind.has_units() &&
      std::find(units.begin(), units.end(), -1) != units.end()) {
    const int k = ChooseUnitsBySimulation(est, orders, options).units;
    for (auto& u : units)
      if (u < 0) u = k;
  }
  const RegressorLayout layout(orders);
  std::vector<RegressionData> data(static_cast<std::size_t>(ny));
  for (int i = 0; i < ny; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    data[ui] = BuildRegressors(est, layout, i);
    CheckSamples(est, i, data[ui].X.rows(), kind.ParameterCount(layout.dim(i), units[ui]));
  }
  std::vector<OutputFit> fits(static_cast<std::size_t>(ny));
  RunParallel(ny, options.threads, [&](int i) {
    const auto ui = static_cast<std::size_t>(i);
    fits[ui] =
        kind.Fit({est, layout, i, data[ui], units[ui], options, std::max(1, options.threads / ny),
                  options.threads, fmt::format("NARX output '{}'", OutputName(est, i))});
  });
  std::vector<std::unique_ptr<Nonlinearity>> maps, initial;
  for (auto& f : fits) {
    maps.push_back(f.map->Clone());
    initial.push_back(f.initial->Clone());
  }
  NarxModel model = MakeModel(est, orders, options, std::move(maps));
  for (const auto& f : fits)
    if (f.refined) {
      s.termination.push_back(f.refine.termination.empty() ? "interrupted before refinement"
                                                           : f.refine.termination);
      s.iterations.push_back(f.refine.iterations);
      s.initial_cost.push_back(f.refine.initial_cost);
      s.final_cost.push_back(f.refine.final_cost);
    }
  // The divergence guard on the one-step model.
  if (!Bounded(model, est, env) && !StepBack(model, fits, est, env, s))
    model = RefitSmaller(est, orders, options, model, s);
  if (options.focus == Focus::kSimulation && options.max_iterations > 0 &&
      !Interrupted(options.interrupt))
    RefineFreeRun(est, orders, options, env, std::move(initial), model, s);
  for (int i = 0; i < ny; ++i) s.units.push_back(model.map(i).Size());
  s.interrupted = Interrupted(options.interrupt);
  if (summary) *summary = s;
  return model;
}

}  // namespace

NarxModel FitArx(const Dataset& est, const NarxOrders& orders, const ArxOptions& options) {
  const bool intercept = options.intercept;
  ValidateOrders(orders, est.ny(), est.nu());
  const RegressorLayout layout(orders);
  const ChannelScaling scaling = ChannelScaling::Estimate(est, intercept);
  const Dataset est_s = scaling.Apply(est);
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  for (int i = 0; i < est.ny(); ++i) {
    const RegressionData d = BuildRegressors(est_s, layout, i);
    const Eigen::Index o = intercept ? 1 : 0;
    CheckSamples(est, i, d.X.rows(), d.X.cols() + o);
    Eigen::MatrixXd A(d.X.rows(), d.X.cols() + o);
    if (intercept) A.col(0).setOnes();
    A.rightCols(d.X.cols()) = d.X;
    const Eigen::VectorXd theta =
        SolveLeastSquares(A, d.y, fmt::format("ARX output '{}'", OutputName(est, i)));
    maps.push_back(std::make_unique<LinearMap>(RegressorProjection::Identity(layout.dim(i)),
                                               intercept, theta));
  }
  NarxModel model(ModelStructure::kArx, est.sample_time_s(), est.inputs(), est.outputs(), orders,
                  std::move(maps));
  if (options.output_limits) model.set_limits(OutputLimits::RangeOf(est_s));
  model = scaling.Unapply(std::move(model));
  model.set_envelope(OutputEnvelope::Around(est));
  return model;
}

NarxModel FitNarx(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                  FitSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  ValidateOrders(orders, est.ny(), est.nu());
  const int ny = est.ny();
  std::vector<int> units(static_cast<std::size_t>(ny), -1);
  const NonlinearityKind& kind = KindOf(options.nonlinearity);
  if (!kind.has_units()) {
    std::fill(units.begin(), units.end(), 0);
  } else {
    CheckUnits(options.units, ny);
    if (options.units.size() == 1)
      std::fill(units.begin(), units.end(), options.units[0]);
    else if (options.units.size() == static_cast<std::size_t>(ny))
      units = options.units;
  }
  if (std::string why; !options.IsValid(&why)) throw InputError(why);

  // Polynomials cannot absorb an offset in their regressors (it would mix
  // the terms): their data is scaled without centring.
  const ChannelScaling scaling = ChannelScaling::Estimate(est, kind.centres_data());
  FitSummary s;
  NarxModel model = scaling.Unapply(FitScaled(scaling.Apply(est), orders, options, units, &s));
  model.set_envelope(OutputEnvelope::Around(est));
  s.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return model;
}

UnitChoice ChooseNetworkUnits(const Dataset& est, const NarxOrders& orders,
                              const NarxFitOptions& options) {
  ValidateOrders(orders, est.ny(), est.nu());
  return ChooseUnitsBySimulation(ChannelScaling::Estimate(est, true).Apply(est), orders, options);
}

std::vector<bool> BoundedFreeRun(const NarxModel& model, const Dataset& data) {
  const OutputEnvelope env =
      model.envelope().empty() ? OutputEnvelope::Around(data) : model.envelope();
  const Eigen::Index lag = model.layout().max_lag();
  std::vector<bool> ok(static_cast<std::size_t>(model.ny()), true);
  for (const auto& e : data.experiments()) {
    if (e.samples() <= lag) continue;
    const Eigen::MatrixXd yhat = model.Simulate(e.u, e.y.topRows(lag));
    for (int i = 0; i < model.ny(); ++i)
      for (Eigen::Index t = lag; t < e.samples() && ok[static_cast<std::size_t>(i)]; ++t)
        if (!env.Contains(i, yhat(t, i))) ok[static_cast<std::size_t>(i)] = false;
  }
  return ok;
}

}  // namespace ugv
