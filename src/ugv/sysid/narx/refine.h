#pragma once
// Iterative refinement of NARX maps by Levenberg-Marquardt (Ceres; the
// one-step refinement of maps above kNormalEquationsAbove parameters runs the
// same algorithm in normal_lm.h), with analytic Jacobians:
//
//  - prediction error:  min_theta sum_t (y(t) - F(phi(t); theta))^2  over the
//    measured regressors (one map at a time);
//  - simulation error:  min_theta sum_t (y(t) - yhat(t))^2  with yhat the
//    free run, its Jacobian from the forward-sensitivity recursion
//      S_i(t) = dF_i/dtheta + sum_{terms y_j(t-l)} dF_i/dx_term S_j(t-l),
//    S = 0 on the measured initial conditions. Outputs that feed each other
//    form one group, refined together.
//
// Simulation error is minimised by multiple shooting over windows: each
// experiment is cut into windows of W samples, each window starts from the
// measured outputs (its first max_lag samples, not scored) and is simulated
// freely to its end. Short windows keep the cost close to convex and cheap to
// differentiate; W grows over stages (a schedule) up to whole experiments,
// the true free-run objective. Every iterate is scored by its free run on the
// hold-out data (early stopping: the best iterate is kept, the search ends
// after `patience` iterations without improvement) and rejected when that
// run leaves the output envelope (narx.h).

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"
#include "ugv/sysid/narx/regressors.h"

namespace ugv {

/// Reported from the fitting threads (the callback must be thread-safe).
struct FitProgress {
  std::string stage;  ///< "select", "frols", "lm-pred", "lm-sim"
  int output = 0;     ///< first output of the group being fitted (0-based)
  int iteration = 0;
  double cost = 0.0;  ///< half sum of squared errors (refine), or residual norm^2 (select)
};

struct RefineResult {
  std::string termination;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool interrupted = false;
  int best_iteration = 0;  ///< simulation search: accepted iterations up to the kept iterate
};

struct RefineOptions {
  int max_iterations = 25;  ///< per stage
  int threads = 1;          ///< Ceres evaluation threads of one problem
  const std::atomic<bool>* interrupt = nullptr;
  std::function<void(const FitProgress&)> progress;
  /// Threads of the normal-equation solver (normal_lm.h), which refines maps
  /// above kNormalEquationsAbove parameters by prediction error; its results
  /// do not depend on them.
  int normal_threads = 1;
};

/// One-step refinement of `f` on the regression data. Returns the parameters
/// of every accepted iterate in `iterates` (the start first), so that a caller
/// can step back to an earlier one. Maps above kNormalEquationsAbove
/// parameters are refined by RunNormalLm, smaller ones by Ceres (RunLm): the
/// same algorithm.
RefineResult RefinePrediction(Nonlinearity& f, const RegressionData& data, int output,
                              const RefineOptions& options,
                              std::vector<Eigen::VectorXd>* iterates = nullptr);

struct SimulationRefineOptions {
  RefineOptions lm;
  /// Window lengths (samples) of the stages, in order; 0 means whole
  /// experiments. Empty: DefaultWindowSchedule.
  std::vector<int> windows;
  const Dataset* holdout = nullptr;  ///< early-stopping data (else the training data)
  int patience = 10;                 ///< iterations without a better hold-out score
  OutputEnvelope envelope;           ///< iterates whose free run leaves it are rejected
};

/// 256 samples (or 4 max_lag if longer), x4 per stage while below half the
/// longest experiment, then whole experiments.
std::vector<int> DefaultWindowSchedule(const Dataset& train, int max_lag);

/// Refines the maps of `group` (outputs feeding only each other) of `model` on
/// the simulation error of `train`. The model keeps the best iterate found (by
/// hold-out free run), which may be the start.
RefineResult RefineSimulation(NarxModel& model, const Dataset& train, const std::vector<int>& group,
                              const SimulationRefineOptions& options);

/// Sum of squared free-run errors of `outputs` over every experiment of `data`;
/// +inf when a run leaves `envelope` (or is non-finite).
double FreeRunError(const NarxModel& model, const Dataset& data, const std::vector<int>& outputs,
                    const OutputEnvelope& envelope);

}  // namespace ugv
