#include "ugv/sysid/polynomial/polynomial_search.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/narx/refine.h"
#include "ugv/sysid/narx/scaling.h"
#include "ugv/sysid/polynomial/frols.h"
#include "ugv/sysid/polynomial/polynomial.h"

namespace ugv {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Binomial(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

struct Combination {
  NarxOrders orders;
  int degree = 1;
  std::vector<FrolsPath> paths;                       ///< per output, on the head
  std::vector<RegressionData> data;                   ///< per output, the head's regressors
  std::vector<std::vector<Eigen::VectorXd>> ls_coef;  ///< least-squares prefixes (lambda = 1)
  double best_a = kInf;                               ///< best pool-A hold-out error
  int best_a_terms = 0;
};

NarxModel PrefixModel(const Dataset& like, const Combination& c,
                      const std::vector<std::vector<Eigen::VectorXd>>& coef, int terms,
                      const OutputLimits& limits) {
  const RegressorLayout layout(c.orders);
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  for (std::size_t i = 0; i < c.paths.size(); ++i) {
    const int k = std::min<int>(terms, static_cast<int>(coef[i].size()));
    std::vector<Monomial> t(c.paths[i].terms.begin(), c.paths[i].terms.begin() + k);
    maps.push_back(std::make_unique<PolynomialMap>(layout.dim(static_cast<int>(i)), std::move(t),
                                                   coef[i][static_cast<std::size_t>(k - 1)]));
  }
  NarxModel m(ModelStructure::kNarx, like.sample_time_s(), like.inputs(), like.outputs(), c.orders,
              std::move(maps));
  m.set_limits(limits);
  return m;
}

/// Squared free-run error on the held-out tails, the runs starting at each
/// experiment's start (so that the tail is reached as in use, after the
/// head's horizon: a model that settles into a wrong state over a long run
/// is caught); +inf when a run diverges. `fit_pct`, if given, receives the
/// mean FitPercent over outputs on the tails.
double TailError(const NarxModel& m, const Dataset& est, double head_fraction,
                 const OutputEnvelope& env, double* fit_pct = nullptr) {
  const Eigen::Index lag = m.layout().max_lag();
  const int ny = m.ny();
  Eigen::VectorXd sse = Eigen::VectorXd::Zero(ny), sum = sse, sum2 = sse;
  double n = 0.0;
  for (const auto& e : est.experiments()) {
    const auto k = std::max<Eigen::Index>(
        lag,
        static_cast<Eigen::Index>(std::floor(head_fraction * static_cast<double>(e.samples()))));
    if (e.samples() <= k) continue;
    bool diverged = false;
    const Eigen::MatrixXd yhat = m.Simulate(e.u, e.y.topRows(lag), &env, &diverged);
    if (diverged) return kInf;
    const auto rows = e.samples() - k;
    const Eigen::MatrixXd y = e.y.bottomRows(rows);
    sse += (y - yhat.bottomRows(rows)).colwise().squaredNorm().transpose();
    sum += y.colwise().sum().transpose();
    sum2 += y.colwise().squaredNorm().transpose();
    n += static_cast<double>(rows);
  }
  if (n == 0.0) return kInf;
  if (fit_pct) {
    *fit_pct = 0.0;
    for (int i = 0; i < ny; ++i) {
      const double var = sum2[i] - sum[i] * sum[i] / n;
      *fit_pct += (var > 0.0 ? 100.0 * (1.0 - std::sqrt(sse[i] / var)) : 0.0) / ny;
    }
  }
  const double total = sse.sum();
  return std::isfinite(total) ? total : kInf;
}

}  // namespace

NarxFitOptions PolynomialFitOptions(const NarxFitOptions& base, const PolynomialChoice& c) {
  NarxFitOptions o = base;
  o.nonlinearity = NonlinearityType::kPolynomial;
  o.polynomial.degree = c.degree;
  o.polynomial.terms = c.terms;
  o.polynomial.max_terms = std::max(o.polynomial.max_terms, c.terms);
  o.polynomial.forgetting = c.forgetting;
  o.focus = c.simulation ? Focus::kSimulation : Focus::kPrediction;
  o.polynomial_terms = c.chosen_terms;
  return o;
}

namespace {

// The search's data and the best candidate so far.
struct SearchState {
  SearchState(const Dataset& est, const NarxFitOptions& b, const PolynomialSearch& s)
      : base(b), search(s), scaling(ChannelScaling::Estimate(est, /*centred=*/false)) {
    ny = est.ny();
    nu = est.nu();
    est_s = scaling.Apply(est);
    std::tie(head, tail) = est_s.SplitByFraction(1.0 - search.holdout_fraction);
    env = OutputEnvelope::Around(head);
    limits = base.output_limits ? OutputLimits::RangeOf(head) : OutputLimits{};
    all.resize(static_cast<std::size_t>(ny));
    std::iota(all.begin(), all.end(), 0);
    best.holdout_error = kInf;
  }
  bool interrupted() const { return base.interrupt && base.interrupt->load(); }
  double TailErrorOf(const NarxModel& m) const {
    return TailError(m, est_s, 1.0 - search.holdout_fraction, env);
  }

  const NarxFitOptions& base;
  const PolynomialSearch& search;
  ChannelScaling scaling;
  int ny = 0, nu = 0;
  Dataset est_s, head, tail;
  OutputEnvelope env;
  OutputLimits limits;
  std::vector<int> all;
  PolynomialChoice best;
  NarxModel best_model;
};

// The FROLS paths of one (lag, degree) on the head; false when the pair is
// not usable (invalid orders, too many candidates, too few samples).
bool MakeCombination(const SearchState& st, const OrderSearch& fixed, int lag, int degree,
                     Combination& c) {
  const int ny = st.ny;
  c.degree = degree;
  c.orders = NarxOrders::Uniform(ny, st.nu, std::max(lag, 0), std::max(lag, 0), 1);
  if (fixed.na) c.orders.na = *fixed.na;
  if (fixed.nb) c.orders.nb = *fixed.nb;
  if (fixed.nk) c.orders.nk = *fixed.nk;
  try {
    ValidateOrders(c.orders, ny, st.nu);
  } catch (const InputError&) {
    return false;
  }
  const RegressorLayout layout(c.orders);
  for (int i = 0; i < ny; ++i)
    if (Binomial(layout.dim(i) + degree, degree) > st.search.max_candidates) return false;
  FrolsOptions fo = st.base.polynomial;
  fo.degree = degree;
  fo.max_terms = st.search.max_terms;
  fo.interrupt = st.base.interrupt;
  fo.progress = nullptr;
  try {
    for (int i = 0; i < ny; ++i) {
      c.data.push_back(BuildRegressors(st.head, layout, i));
      c.paths.push_back(FrolsSelect(c.data.back().X, c.data.back().y, fo, "polynomial search"));
    }
  } catch (const InputError&) {
    return false;  // too few samples at this lag
  }
  return true;
}

// Pool A: every prefix, every forgetting factor (the prefix errors also rank
// the pairs for pool B).
void ScoreLeastSquares(SearchState& st, Combination& c) {
  for (double lambda : st.search.forgetting) {
    std::vector<std::vector<Eigen::VectorXd>> coef;
    for (int i = 0; i < st.ny; ++i)
      coef.push_back(PrefixCoefficients(c.data[static_cast<std::size_t>(i)].X,
                                        c.data[static_cast<std::size_t>(i)].y,
                                        c.paths[static_cast<std::size_t>(i)].terms, lambda));
    if (lambda == 1.0) c.ls_coef = coef;  // pool B starts from these
    int longest = 0;
    for (const auto& v : coef) longest = std::max(longest, static_cast<int>(v.size()));
    for (int k = 1; k <= longest; ++k) {
      NarxModel m = PrefixModel(st.head, c, coef, k, st.limits);
      const double e = st.TailErrorOf(m);
      ++st.best.candidates_scored;
      if (e < c.best_a) {
        c.best_a = e;
        c.best_a_terms = k;
      }
      if (st.search.least_squares_pool && e < st.best.holdout_error) {
        st.best = {c.orders, c.degree, k, lambda, false, {}, e, 0.0, st.best.candidates_scored, {}};
        st.best_model = std::move(m);
      }
    }
  }
}

// Pool B: simulation-error refinement of the most promising pairs.
void ScoreSimulation(SearchState& st, const std::vector<Combination>& combos) {
  std::vector<std::size_t> order(combos.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return combos[a].best_a < combos[b].best_a;
  });
  if (order.size() > static_cast<std::size_t>(st.search.refine_combinations))
    order.resize(static_cast<std::size_t>(st.search.refine_combinations));
  if (!st.search.simulation_pool) order.clear();
  for (std::size_t idx : order) {
    const Combination& c = combos[idx];
    std::vector<std::vector<Eigen::VectorXd>> coef = c.ls_coef;
    if (coef.empty())  // the forgetting grid left out lambda = 1
      for (int i = 0; i < st.ny; ++i) {
        const RegressionData& d = c.data[static_cast<std::size_t>(i)];
        coef.push_back(
            PrefixCoefficients(d.X, d.y, c.paths[static_cast<std::size_t>(i)].terms, 1.0));
      }
    int longest = 0;
    for (const auto& v : coef) longest = std::max(longest, static_cast<int>(v.size()));
    for (int k : st.search.refine_terms) {
      if (k > longest || st.interrupted()) break;
      NarxModel m = PrefixModel(st.head, c, coef, k, st.limits);
      SimulationRefineOptions so;
      so.lm = {st.base.max_iterations, 1, st.base.interrupt, nullptr};
      so.windows = st.base.windows;
      so.holdout = &st.tail;
      so.patience = st.base.patience;
      so.envelope = st.env;
      // All outputs refined together (with uniform lags they feed each other).
      RefineSimulation(m, st.head, st.all, so);
      const double e = st.TailErrorOf(m);
      ++st.best.candidates_scored;
      if (e < st.best.holdout_error) {
        st.best = {c.orders, c.degree, k, 1.0, true, {}, e, 0.0, st.best.candidates_scored, {}};
        st.best_model = std::move(m);
      }
    }
  }
}

}  // namespace

PolynomialChoice ChoosePolynomial(const Dataset& est, const NarxFitOptions& base,
                                  const OrderSearch& fixed, const PolynomialSearch& search) {
  SearchState st(est, base, search);
  std::vector<int> lags;
  if (fixed.na && fixed.nb && fixed.nk)
    lags = {-1};
  else
    for (int l = 1; l <= search.max_lag; ++l) lags.push_back(l);
  std::vector<Combination> combos;
  for (int lag : lags)
    for (int degree = search.min_degree;
         degree <= search.max_degree && !(st.interrupted() && !combos.empty()); ++degree) {
      Combination c;
      if (!MakeCombination(st, fixed, lag, degree, c)) continue;
      ScoreLeastSquares(st, c);
      combos.push_back(std::move(c));
    }
  ScoreSimulation(st, combos);
  PolynomialChoice& best = st.best;
  if (!std::isfinite(best.holdout_error))
    throw InputError(
        "polynomial NARX: no candidate (degree, lags, terms) has a bounded free run on the "
        "held-out estimation data");
  TailError(st.best_model, st.est_s, 1.0 - search.holdout_fraction, st.env, &best.holdout_fit_pct);
  // The terms themselves, not only their number: FROLS on all the data
  // may order the candidates differently, and the count chosen for one path
  // does not carry over to another.
  for (int i = 0; i < st.ny; ++i)
    best.chosen_terms.push_back(dynamic_cast<const PolynomialMap&>(st.best_model.map(i)).terms());
  best.model = st.scaling.Unapply(std::move(st.best_model));
  best.model.set_envelope(OutputEnvelope::Around(est));
  return best;
}

NarxModel FitPolynomialChoice(const Dataset& est, const PolynomialChoice& c,
                              const NarxFitOptions& base, FitSummary* summary) {
  if (!c.simulation) return FitNarx(est, c.orders, PolynomialFitOptions(base, c), summary);
  if (summary) {
    *summary = {};
    for (int i = 0; i < c.model.ny(); ++i)
      summary->units.push_back(
          static_cast<int>(c.chosen_terms[static_cast<std::size_t>(i)].size()));
    summary->termination.push_back(
        "simulation error on the head of each experiment, early stopping on its tail (the "
        "scored candidate)");
    summary->iterations.push_back(0);
    summary->initial_cost.push_back(c.holdout_error);
    summary->final_cost.push_back(c.holdout_error);
  }
  return c.model;
}

}  // namespace ugv
