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
//
// Two free runs: "simulation" reads the data as recorded (a direct nk = 0 input
// term reads u(t)); "simulation held" runs the model as the closed-loop plant does
// (NarxModel::SimulateHeld: the command is held one sample, so such a term reads
// u(t-1)). They differ only for models with nk = 0 terms; the held one is the model
// the simulator uses.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
double Nrmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
double Rmse(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat);
/// The median of `v` (the mean of the middle two for an even count); NaN when empty.
double Median(std::vector<double> v);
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
  /// The free run with held inputs (filled when DatasetMetrics::held_scored).
  double fit_simulation_held_pct = 0.0;
  double rmse_simulation_held = 0.0;
  double nrmse_simulation_held = 0.0;
  bool stable_free_run_held = true;
};

struct DatasetMetrics {
  std::vector<OutputMetrics> outputs;
  double fpe = 0.0;
  Eigen::Index samples = 0;  ///< compared samples per output
  bool held_scored = false;  ///< the *_held metrics were computed
};

/// Predicts and simulates every experiment of `data` with `model`; with
/// `score_held_inputs` also the free run as the plant runs the model (the reports
/// of identify and validate; the structure searches score only the recorded run).
/// Throws InputError if the channels differ or no experiment is longer than max_lag.
DatasetMetrics EvaluateModel(const NarxModel& model, const Dataset& data,
                             bool score_held_inputs = false);

/// The metrics of given runs on `data`: per experiment its one-step
/// predictions and free runs (N x ny; experiments not longer than `skip` are
/// left out and their entries may be empty), and optionally the free runs with
/// held inputs; the first `skip` samples of each experiment are not scored.
/// For models that have no other predictor (an output-error grey-box model),
/// the prediction is the free run. Throws InputError when nothing is scored.
DatasetMetrics ScoreRuns(const Dataset& data, const std::vector<Eigen::MatrixXd>& predicted,
                         const std::vector<Eigen::MatrixXd>& simulated,
                         const std::vector<Eigen::MatrixXd>* held, Eigen::Index skip,
                         const OutputEnvelope& env, int num_parameters);

/// {"outputs": [{name, fit_prediction_pct, fit_simulation_pct, rmse_prediction,
/// rmse_simulation, nrmse_prediction, nrmse_simulation, stable_free_run
/// [, fit_simulation_held_pct, rmse_simulation_held, nrmse_simulation_held,
/// stable_free_run_held]}], "fpe", "samples"} (the held keys when held_scored)
nlohmann::json MetricsToJson(const DatasetMetrics& m);
/// A small fixed-width table for terminals, one line per output.
std::string FormatMetrics(const std::string& title, const DatasetMetrics& m);
/// A model that only fits its own excitation: its free run on held-out data is
/// much worse than on its estimation data. Identify and validate warn above this ratio.
inline constexpr double kGeneralisationWarnRatio = 2.0;

/// Per output: the free-run RMSE on `held_out` over the one on `estimation`
/// (+inf when the estimation free run is exact and the held-out one is not;
/// NaN when either run diverged or the outputs differ).
std::vector<double> FreeRunErrorRatios(const DatasetMetrics& estimation,
                                       const DatasetMetrics& held_out);
/// One line per output whose ratio exceeds kGeneralisationWarnRatio: "output
/// 'y': the free-run RMSE on the validation data is 15.0 times the one on the
/// estimation data".
std::vector<std::string> GeneralisationWarnings(const DatasetMetrics& estimation,
                                                const DatasetMetrics& held_out,
                                                const std::string& held_out_name = "validation");

/// Names of the outputs whose free run diverged (empty: all bounded).
std::vector<std::string> DivergedOutputs(const DatasetMetrics& m);
/// The same for the free run with held inputs (empty when it was not scored).
std::vector<std::string> DivergedHeldOutputs(const DatasetMetrics& m);
/// "output 'y': fit_prediction_pct = nan" for every metric that is not a finite
/// number (FPE only when NaN: it is +inf by definition when d >= N; the
/// simulation metrics of a free run already flagged as diverged are left to
/// DivergedOutputs). A model with such a metric overflows on the data:
/// callers treat it as an error.
std::vector<std::string> NonFiniteMetrics(const DatasetMetrics& m);

}  // namespace ugv
