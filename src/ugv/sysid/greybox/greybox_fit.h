#pragma once
// Estimation of a grey-box model (greybox.h) by simulation error, as MATLAB's
// nlgreyest with an output-error criterion:
//
//   min_{theta_free, x0}  sum_experiments sum_k  sum_i  ((yhat_i(k) - y_i(k)) / s_i)^2
//
// yhat the free run of the model from the experiment's initial state x0; s_i
// the standard deviation of output i over the estimation data (so outputs in
// different units weigh alike and the fit does not depend on the units). Free
// parameters stay inside their bounds (Ceres' bounded Levenberg-Marquardt);
// fixed ones keep their values. Jacobians are exact: the free run is written
// once as a template (GreyboxAdvance) and differentiated by Ceres' automatic
// differentiation (DynamicAutoDiffCostFunction), through the RK4 sub-steps.
//
// Initial states (GreyboxModel::initial_states): fixed, from the data, or
// fitted per experiment (one n_x block each, started from the data).
//
// Multiple shooting (the same window schedule as the NARX simulation-error
// search, refine.h): in a stage of window length W, every experiment is cut
// into windows of W samples; each window after an experiment's first starts
// from its own state s_w (a shooting node, a free parameter block started from
// the data at the window's first sample, GreyboxStructure::InitialState), and
// a continuity residual ties the end of the previous window to it,
//
//   r_c = sqrt(W) (x_end - s_w) / scale      (per state; scale: GreyboxState::scale)
//
// so that a mismatch of one state scale weighs as much as an output error of
// one standard deviation over the whole window. Short windows keep the
// problem close to convex; W grows over the stages (default 256 samples, x4,
// then whole experiments), each stage starting from the last one's
// parameters; the last stage, whole experiments without nodes, is the free-run
// criterion itself.
//
// Several starts (GreyboxFitOptions::starts): physical models have local
// optima; further starts from random multiples of the starting values run the
// whole schedule again, and the lowest estimation cost wins (validation data
// never takes part).
//
// A penalty (GreyboxFitOptions::penalty) adds 1/2 sum_k lambda_k theta_k^2 to
// every stage's cost (the hybrid structures' network weights, hybrid.h).
//
// Uncertainty, at the optimum of the last stage (J the Jacobian of the
// weighted residuals w.r.t. the free parameters and fitted initial states, N
// residuals, d estimated values):
//
//   sigma^2 = 2 cost / (N - d),   Cov(theta) = sigma^2 (J'J)^-1     (ceres::Covariance, dense SVD)
//   95 % interval: theta_j +- t_{0.975, N-d} sqrt(Cov_jj)
//
// valid for white output noise and a parameter away from its bounds; a
// rank-deficient J (parameters the data cannot tell apart) gives no
// intervals and says so (GreyboxEstimate::covariance).

#include <cstdint>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/greybox/greybox.h"
#include "ugv/sysid/narx/refine.h"

namespace ugv {

struct GreyboxFitOptions {
  RefineOptions lm;          ///< iterations per stage, threads, interrupt, progress ("greybox")
  std::vector<int> windows;  ///< window lengths per stage (0: whole experiments); empty: default
  /// Starts of the whole schedule: the first from the model's values, each
  /// further one from every free value times a log-uniform factor in [1/3, 3]
  /// (uniform within finite bounds for a value of 0), clamped to the bounds;
  /// the lowest final estimation cost wins (local optima of physical models).
  int starts = 1;
  std::uint64_t seed = 1;  ///< of the further starts
  /// Quadratic penalty (ridge): per parameter of the model, in its order
  /// (empty: none), the weight lambda_k of 1/2 lambda_k theta_k^2 added to the
  /// cost, as residuals sqrt(lambda_k) theta_k of every free parameter with
  /// lambda_k > 0 (the prior theta_k ~ N(0, sigma^2 / lambda_k) for weighted
  /// residuals of variance sigma^2). The intervals include it; the noise
  /// variance and degrees of freedom are of the data's residuals alone.
  std::vector<double> penalty;
};

struct GreyboxFitSummary {
  RefineResult lm;  ///< over all stages (initial cost of the first, final of the last)
  std::vector<std::string> stages;  ///< one line per stage: windows, iterations, termination
  int best_start = 1;               ///< the start kept (1: from the model's values)
};

/// Two-sided 95 % quantile of Student's t with `dof` degrees of freedom
/// (Cornish-Fisher expansion about the normal 1.95996; exact to 1e-3 for dof >= 3).
double StudentT975(int dof);

/// Fits the free parameters (and, with InitialStates::kFit, the initial
/// state of every experiment) of `model` to `data`, and fills
/// model.mutable_estimate() (standard deviations, initial states). Throws
/// InputError for data whose channel counts or sample time differ from the
/// model's, an experiment shorter than 2 samples, or parameters outside their
/// bounds (GreyboxModel::Validate).
GreyboxFitSummary FitGreybox(GreyboxModel& model, const Dataset& data,
                             const GreyboxFitOptions& options = {});

/// The weighted simulation residuals of `model` on `data` (as FitGreybox
/// minimises them, one experiment after another, outputs interleaved) and,
/// when `jacobian` is given, their Jacobian w.r.t. the free parameters by
/// automatic differentiation (rows: residuals, columns: free parameters in
/// order). Initial states as the model says (fitted ones from the estimate
/// when the experiment names match, else from the data).
Eigen::VectorXd GreyboxResiduals(const GreyboxModel& model, const Dataset& data,
                                 Eigen::MatrixXd* jacobian = nullptr);

}  // namespace ugv
