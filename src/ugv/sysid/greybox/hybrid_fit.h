#pragma once
// Fitting a hybrid grey-box model (hybrid.h): the grey box alone first, then
// the grey box and its residual network jointly, with an L2 penalty on the
// network's weights (docs/identification.md, "Hybrid: grey box + neural
// residual"):
//
//   min  sum ((yhat - y) / s)^2 + lambda sum w^2,    lambda = sigma^2 / sigma_w^2
//
// sigma^2 the grey box's residual variance (the weighted free-run residuals'
// mean square, GreyboxResidualVariance: what the network may explain at
// most) and sigma_w the prior standard deviation of the scaled weights: the
// MAP estimate for weights w ~ N(0, sigma_w^2) and residuals of variance
// sigma^2. The network starts at W2 = 0, so the joint fit starts at the grey
// box.
//
// The grey box is fitted alone on the estimation data (with the options'
// starts), the network's scales are set from its free run, and the joint fit
// runs from there, once per draw of the network's input weights
// (HybridFitOptions::draws); the lowest cost wins.
//
// sigma_w = 0.1 by default: a priori the network corrects the state
// derivative by about a tenth of its typical rate, the grey box dominant.
//
// The network is kept only if it predicts held-out estimation data better
// than the grey box (HybridFitOptions::tail > 0; validation data never take
// part). The last eighth of every estimation experiment is held out (the
// tail); on the rest (the head) the grey box is refitted (one start, from its
// fit), then the hybrid from every draw; each is scored by its free run over
// the whole experiment from the state fitted at its start, on the tail, with
// the fit's output weighting (root mean square), and so is the head's grey
// box. If no draw beats it, the network is off: its weights fixed, the output
// weights at zero (the model is the grey box fitted on the whole data).

#include <cstdint>
#include <limits>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/greybox/greybox.h"
#include "ugv/sysid/greybox/greybox_fit.h"

namespace ugv {

struct HybridFitOptions {
  /// Windows, iterations, threads, interrupt; starts and seed of the grey box
  /// alone (the joint fit starts once per draw, from it).
  GreyboxFitOptions fit;
  double prior = 0.1;  ///< sigma_w, > 0
  /// Fraction of each estimation experiment held out for the check of the
  /// network (0: no check, the network is kept).
  double tail = 0.125;
  /// Draws of the network's input weights (the first the model's own, the
  /// others from the seed), each a joint fit. A saved network is fitted once.
  int draws = 2;
  /// Fit the grey box alone first. False: the model's grey-box values are
  /// kept as they are (a saved grey box, --init).
  bool fit_greybox = true;
  /// The model's network (scales and weights) is a saved one: kept as the start.
  bool network_given = false;
};

struct HybridFitSummary {
  bool greybox_fitted = false;
  GreyboxFitSummary greybox;  ///< the grey box alone
  GreyboxFitSummary joint;    ///< the last fit (jointly, or the grey box with the network off)
  double prior = 0.0;         ///< sigma_w
  double penalty = 0.0;       ///< lambda of the joint fit (0: the network is off)
  int draws = 1;              ///< of the network, per joint fit
  bool network = true;        ///< false: the check turned it off
  /// The check (tail > 0): samples of the heads and tails over all
  /// experiments, the tail's weighted free-run RMSE of the head's grey box and
  /// of the head's hybrid from every draw.
  int head_samples = 0, tail_samples = 0;
  double tail_rmse_greybox = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> tail_rmse_hybrid;
};

/// Fits `model`, a hybrid (HybridStructure) whose grey-box values, initial
/// states, fixed flags and (unless network_given) seeded weights are the
/// start. Throws InputError for a model that is not a hybrid, sigma_w <= 0,
/// or, with the check, data with no experiment long enough to hold out a tail
/// (8 samples).
HybridFitSummary FitHybrid(GreyboxModel& model, const Dataset& data,
                           const HybridFitOptions& options);

}  // namespace ugv
