#pragma once
// Residual analysis of a model on a dataset, as MATLAB's `resid`: are the
// one-step prediction errors white, and are they independent of the inputs?
//
// Residuals, per output i and experiment x (t from the model's max_lag on,
// as in metrics.h: the first max_lag samples are initial conditions):
//
//   e_i(t) = y_i(t) - yhat_i(t | t-1)
//
// With N the pooled number of samples (over all experiments), the pooled
// means m_e, m_u and the pooled (biased, 1/N) standard deviations s_e, s_u:
//
//   R_ee(tau) = 1/N  sum_x sum_t (e(t) - m_e)(e(t-tau) - m_e),    tau = 0 .. M
//   R_ue(tau) = 1/N  sum_x sum_t (e(t) - m_e)(u(t-tau) - m_u),    tau = -M .. M
//   r_ee(tau) = R_ee(tau) / s_e^2        (so r_ee(0) = 1)
//   r_ue(tau) = R_ue(tau) / (s_u s_e)
//
// where each inner sum runs only over t for which both t and t-tau are
// scored samples of the same experiment x (no product reaches across an
// experiment boundary or into the initial conditions). tau > 0 in r_ue means
// the input leads the residual: a residual that depends on u(t-3) peaks at
// tau = 3; peaks at tau < 0 point to output feedback into the input.
//
// Confidence bound: under the null hypothesis (white residuals, independent
// of the inputs) each r(tau), tau != 0, is approximately N(0, 1/N), so
//
//   bound_99 = 2.576 / sqrt(N)
//
// holds 99 % of the values per lag. Verdicts per output: `white` when no
// r_ee(tau), tau = 1 .. M, lies outside the bound; `independent of inputs`
// when no r_ue(tau), tau = -M .. M, of any input does. Each test is at 1 %
// per lag, so over M = 25 lags about 22 % of truly white residuals show at
// least one lag outside: a verdict with one marginal lag is weak evidence.
//
// A channel with zero variance (a constant residual, e.g. of a perfect model
// on noise-free data, or a constant input) has no defined correlation: its
// correlations are reported as 0 and flagged (`*_zero_variance`), never NaN.
// A constant residual gets no verdict (false here, null in JSON); a constant
// input only drops out of the input test (its r_ue is 0).

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/narx.h"

namespace ugv {

constexpr int kDefaultResidualLags = 25;     ///< M, as MATLAB `resid`
constexpr double kResidualBoundZ99 = 2.576;  ///< two-sided 99 % normal quantile

/// Residuals and inputs of one experiment over its scored samples, aligned by row.
struct ResidualSegment {
  Eigen::MatrixXd e;  ///< n x ny residuals
  Eigen::MatrixXd u;  ///< n x nu inputs of the same samples
};

/// How many lags of a correlation lie outside the bound and the largest |r|.
struct LagSummary {
  int outside = 0;  ///< lags with |r| > bound
  int tested = 0;   ///< lags tested
  double max_abs = 0.0;
  int max_abs_tau = 0;  ///< tau of max_abs
};

struct CrossCorrelation {
  Channel input;
  bool input_zero_variance = false;  ///< constant input: values are all 0
  Eigen::VectorXd r;                 ///< r_ue(tau) at index tau + M, tau = -M .. M
  LagSummary summary;                ///< over tau = -M .. M
};

struct OutputResiduals {
  Channel output;
  double residual_mean = 0.0;           ///< pooled mean of e, in the output's unit
  double residual_std = 0.0;            ///< pooled standard deviation s_e, in the output's unit
  bool residual_zero_variance = false;  ///< constant residual: correlations are all 0
  Eigen::VectorXd autocorrelation;      ///< r_ee(tau), tau = 0 .. M
  LagSummary whiteness;                 ///< over tau = 1 .. M
  bool white = false;
  std::vector<CrossCorrelation> cross;  ///< one per input
  LagSummary input_dependence;          ///< over all inputs and tau = -M .. M
  int input_dependence_input = -1;      ///< input of input_dependence.max_abs (-1: none)
  bool independent_of_inputs = false;
};

struct ResidualAnalysis {
  int max_tau = kDefaultResidualLags;  ///< M
  Eigen::Index samples = 0;            ///< N, pooled per output
  int experiments = 0;                 ///< experiments that contributed samples
  double bound_99 = 0.0;               ///< 2.576 / sqrt(N)
  std::vector<OutputResiduals> outputs;
};

/// One-step residuals of every experiment of `data` longer than the model's
/// max_lag (the first max_lag samples left out). Throws InputError if the
/// channels differ, no experiment is longer than max_lag, or a residual is
/// not finite (naming the output and the experiment).
std::vector<ResidualSegment> OneStepResiduals(const NarxModel& model, const Dataset& data);

/// The correlation analysis of given residual segments (all with the columns
/// of `inputs` and `outputs`). Throws InputError if there are no samples or
/// max_tau < 1.
ResidualAnalysis AnalyseResiduals(const std::vector<ResidualSegment>& segments,
                                  const std::vector<Channel>& inputs,
                                  const std::vector<Channel>& outputs,
                                  int max_tau = kDefaultResidualLags);

/// OneStepResiduals + AnalyseResiduals.
ResidualAnalysis AnalyseResiduals(const NarxModel& model, const Dataset& data,
                                  int max_tau = kDefaultResidualLags);

/// {"max_tau", "samples", "experiments", "bound_99", "outputs": [{"name", "unit",
/// "residual_mean", "residual_std", "residual_zero_variance", "autocorrelation": [M+1],
/// "white", "autocorrelation_outside", "autocorrelation_max_abs",
/// "autocorrelation_max_abs_tau", "independent_of_inputs", "cross_correlation_outside",
/// "cross_correlation_max_abs", "cross_correlation_max_abs_tau",
/// "cross_correlation_max_abs_input", "cross_correlation": [{"input",
/// "input_zero_variance", "tau_first": -M, "values": [2M+1], "outside", "max_abs",
/// "max_abs_tau"}]}]}
nlohmann::json ResidualsToJson(const ResidualAnalysis& r);
/// Two lines per output (whiteness, input dependence) for terminals.
std::string FormatResiduals(const std::string& title, const ResidualAnalysis& r);

}  // namespace ugv
