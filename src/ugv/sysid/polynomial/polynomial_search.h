#pragma once
// Structure choice of polynomial NARX models on estimation data only. For
// every degree (1 .. max_degree) and uniform lag (na = nb = 1 .. max_lag,
// nk = 1, unless the orders are given), FROLS orders the candidate terms on
// the head of each estimation experiment (frols.h); then two pools of
// candidate models are scored by their free run on the held-out tail (from
// its first measured samples, saturated at the estimation range as the final
// model is, diverged runs rejected):
//
//  A. every prefix of the FROLS path (1 .. max_terms terms), coefficients by
//     least squares weighted with each forgetting factor of the grid;
//  B. for the `refine_combinations` (degree, lag) pairs best in pool A, the
//     prefixes of `refine_terms` terms refined on the simulation error of the
//     head (multiple shooting, early stopping on the tail; refine.h).
//
// The candidate with the smallest hold-out error wins; FitFamily then fits
// its structure (degree, orders, number of terms, forgetting, focus) on all
// the estimation data. Polynomial regressors are scaled without centring.

#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/order_selection.h"
#include "ugv/sysid/polynomial/polynomial.h"

namespace ugv {

struct PolynomialSearch {
  int min_degree = 1;
  int max_degree = 3;
  int max_lag = 5;
  int max_terms = 40;
  std::vector<double> forgetting = {1.0, 0.995, 0.99, 0.98, 0.97};
  std::vector<int> refine_terms = {2, 3, 4, 5, 6, 7, 8, 10, 12, 15, 20};
  int refine_combinations = 4;
  bool least_squares_pool = true;  ///< pool A (focus prediction)
  bool simulation_pool = true;     ///< pool B (focus simulation)
  /// (degree, lag) pairs with more candidate terms than this are skipped.
  int max_candidates = 2000;
  double holdout_fraction = 0.25;
};

struct PolynomialChoice {
  NarxOrders orders;
  int degree = 2;
  int terms = 1;
  double forgetting = 1.0;
  bool simulation = false;                          ///< pool B: refine on the simulation error
  std::vector<std::vector<Monomial>> chosen_terms;  ///< per output: the prefix of its path
  double holdout_error = 0.0;    ///< squared free-run error on the tail (scaled units)
  double holdout_fit_pct = 0.0;  ///< its mean free-run FitPercent over outputs
  int candidates_scored = 0;
  /// The scored candidate itself, in the data's units (trained on the head).
  NarxModel model;
};

/// Throws InputError when no candidate is bounded on the hold-out data.
PolynomialChoice ChoosePolynomial(const Dataset& estimation, const NarxFitOptions& base,
                                  const OrderSearch& orders, const PolynomialSearch& search = {});

/// `base` with the choice applied (nonlinearity, degree, terms, forgetting, focus).
NarxFitOptions PolynomialFitOptions(const NarxFitOptions& base, const PolynomialChoice& c);

/// The final model of a choice: a least-squares candidate (pool A) is refitted
/// on all of `estimation` with its terms and forgetting factor; a
/// simulation-error candidate (pool B) is the scored model itself -- a new
/// search from another start can end in another local optimum, which the
/// hold-out would not have checked.
NarxModel FitPolynomialChoice(const Dataset& estimation, const PolynomialChoice& c,
                              const NarxFitOptions& base, FitSummary* summary = nullptr);

}  // namespace ugv
