#pragma once
// Regressors with MATLAB `nlarx` / `arx` semantics (thesis eq. 2.8-2.10; docs/identification.md).
//
// For output i of a MIMO model with ny outputs and nu inputs, the regressor
// vector at sample t is, in this order,
//   y_j(t-1), ..., y_j(t-na_ij)                    for j = 0 .. ny-1
//   u_k(t-nk_ik), ..., u_k(t-nk_ik-nb_ik+1)         for k = 0 .. nu-1
// A term with nk = 0 reads the input at the same sample (direct feedthrough).
// Within one experiment the first usable sample is t = max_lag (the largest
// lag of any term of any output), so that every output is predicted on the
// same samples; regressors never reach across an experiment boundary.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"

namespace ugv {

/// Model orders, MATLAB layout: na is ny x ny, nb and nk are ny x nu.
struct NarxOrders {
  Eigen::MatrixXi na;
  Eigen::MatrixXi nb;
  Eigen::MatrixXi nk;
  int ny() const { return static_cast<int>(na.rows()); }
  int nu() const { return static_cast<int>(nb.cols()); }
  /// Orders where every entry of na is `na`, of nb is `nb`, of nk is `nk`.
  static NarxOrders Uniform(int ny, int nu, int na, int nb, int nk);
  /// The thesis preset (2 x 2): na = [1 0; 0 1], nb = [2 2; 2 2], nk = [1 0; 0 1].
  static NarxOrders ThesisPreset();
};

/// Throws InputError naming the field if sizes do not match (ny, nu), an
/// order is negative, or an output has no regressor at all.
void ValidateOrders(const NarxOrders& orders, int ny, int nu);

/// Parses a CLI order list: one number for all entries, or rows*cols numbers
/// in row-major order (e.g. "1,0,0,1" for [1 0; 0 1]).
Eigen::MatrixXi ParseOrderMatrix(const std::vector<int>& values, int rows, int cols,
                                 const std::string& flag);

/// One regressor: a past output or a (possibly current) input.
struct RegressorTerm {
  bool is_output = true;
  int channel = 0;
  int lag = 1;  ///< samples back; 0 only for inputs with nk = 0
};

/// The regressor terms of every output and the common maximum lag.
class RegressorLayout {
 public:
  RegressorLayout() = default;
  explicit RegressorLayout(const NarxOrders& orders);
  int ny() const { return static_cast<int>(terms_.size()); }
  const std::vector<RegressorTerm>& terms(int output) const {
    return terms_[static_cast<std::size_t>(output)];
  }
  int dim(int output) const { return static_cast<int>(terms(output).size()); }
  int max_lag() const { return max_lag_; }
  /// Human-readable names, e.g. "y1(t-1)", "u2(t)".
  std::vector<std::string> Names(int output, const std::vector<Channel>& inputs,
                                 const std::vector<Channel>& outputs) const;

 private:
  std::vector<std::vector<RegressorTerm>> terms_;
  int max_lag_ = 0;
};

/// Regressor matrix and target of one output over one experiment, built from
/// measured data (one-step prediction). Rows are samples t = max_lag .. N-1.
struct RegressionData {
  Eigen::MatrixXd X;  ///< rows x dim
  Eigen::VectorXd y;  ///< rows
};

/// Stacks the regressors of output `output` over all experiments of `data`.
/// Experiments shorter than max_lag + 1 samples contribute nothing.
RegressionData BuildRegressors(const Dataset& data, const RegressorLayout& layout, int output);

/// The same for one experiment's matrices.
RegressionData BuildRegressors(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y,
                               const RegressorLayout& layout, int output);

}  // namespace ugv
