#pragma once
// Goodness of fit as MATLAB defines it (docs/identification.md; `compare`, `goodnessOfFit`, `fpe`):
//
//   FitPercent = 100 (1 - |y - yhat| / |y - mean(y)|)      per output
//   NRMSE      = |y - yhat| / |y - mean(y)|                 (= 1 - Fit/100; SysIdentPy's RRSE)
//   RMSE       = sqrt(mean((y - yhat)^2))
//   FPE        = det(E'E / N) (1 + d/N) / (1 - d/N)         E: N x ny one-step errors, d parameters
//
// Errors are pooled over all experiments of a dataset. The first max_lag
// samples of each experiment are the measured initial conditions of both the
// one-step prediction and the free-run simulation and are left out.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/dataset.h"
#include "ugv/sysid/narx.h"

namespace ugv {

double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
double Nrmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
double Rmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
/// Akaike's final prediction error; +inf when d >= N.
double Fpe(const Eigen::MatrixXd& errors, int num_parameters);

struct OutputMetrics {
  std::string name;
  double fit_prediction_pct = 0.0;
  double fit_simulation_pct = 0.0;
  double rmse_prediction = 0.0;
  double rmse_simulation = 0.0;
  double nrmse_prediction = 0.0;
  double nrmse_simulation = 0.0;
  /// The free run stayed finite and inside the model's output envelope
  /// (narx.h; the envelope around this data for models without one).
  bool stable_free_run = true;
};

struct DatasetMetrics {
  std::vector<OutputMetrics> outputs;
  double fpe = 0.0;
  Eigen::Index samples = 0;  ///< compared samples per output
};

/// Predicts and simulates every experiment of `data` with `model`. Throws
/// InputError if the channels differ or no experiment is longer than max_lag.
DatasetMetrics EvaluateModel(const NarxModel& model, const Dataset& data);

/// {"outputs": [{name, fit_prediction_pct, fit_simulation_pct, rmse_prediction,
/// rmse_simulation, nrmse_prediction, nrmse_simulation, stable_free_run}], "fpe", "samples"}
nlohmann::json MetricsToJson(const DatasetMetrics& m);
/// A small fixed-width table for terminals, one line per output.
std::string FormatMetrics(const std::string& title, const DatasetMetrics& m);
/// Names of the outputs whose free run diverged (empty: all bounded).
std::vector<std::string> DivergedOutputs(const DatasetMetrics& m);
/// "output 'y': fit_prediction_pct = nan" for every metric that is not a finite
/// number (FPE only when NaN: it is +inf by definition when d >= N; the
/// simulation metrics of a free run already flagged as diverged are left to
/// DivergedOutputs). A model with such a metric overflows on the data:
/// callers treat it as an error.
std::vector<std::string> NonFiniteMetrics(const DatasetMetrics& m);

}  // namespace ugv
