#pragma once
// A MIMO ARX or NARX model (thesis eq. 2.8 and 2.10-2.11; docs/identification.md):
//
//   y_i(t) = F_i( phi_i(t) ),   i = 1 .. ny,
//
// with phi_i the regressors of regressors.h and F_i one Nonlinearity per
// output. ARX is the special case F_i(phi) = phi * theta_i (a LinearMap on the
// raw regressors, no offset), i.e. A(q) y = B(q) u + e with
// theta_i = [-a_i1 .. ; b_i1 ..] in regressor order.
//
// Initial conditions: both Predict and Simulate take the first max_lag
// samples of each experiment from the measured outputs (as MATLAB's `compare`
// with measured initial conditions); those samples carry no error.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/regressors.h"

namespace ugv {

enum class ModelStructure { kArx, kNarx };

/// The band of plausible outputs. A free run that turns non-finite or leaves
/// it has diverged: the identification rejects such candidates and the
/// reports flag such runs. Made from the estimation outputs: per output
/// [min - f R, max + f R], R = max - min, f = 10 by default.
struct OutputEnvelope {
  Eigen::VectorXd lo, hi;  ///< per output; empty: no envelope (only finiteness is checked)
  bool empty() const { return lo.size() == 0; }
  bool Contains(int output, double v) const {
    return std::isfinite(v) && (empty() || (v >= lo[output] && v <= hi[output]));
  }
  static OutputEnvelope Around(const Dataset& data, double factor = 10.0);
};

/// Saturation of the model's output (as a Hammerstein-Wiener output
/// saturation): y_i = min(max(F_i(phi), lo_i), hi_i). Identification sets it
/// to the range of the estimation outputs by default, so that a model never
/// extrapolates beyond the levels it was identified on (a tank that
/// overflows, a motor at full speed); empty: no saturation.
struct OutputLimits {
  Eigen::VectorXd lo, hi;
  bool empty() const { return lo.size() == 0; }
  /// Non-finite values pass unchanged, so that a broken map stays visible.
  double Apply(int output, double v) const {
    return empty() || !std::isfinite(v) ? v : std::min(std::max(v, lo[output]), hi[output]);
  }
  /// The range of the outputs of `data` (per output min .. max).
  static OutputLimits RangeOf(const Dataset& data);
};

class NarxModel {
 public:
  NarxModel() = default;
  NarxModel(ModelStructure structure, double sample_time_s, std::vector<Channel> inputs,
            std::vector<Channel> outputs, NarxOrders orders,
            std::vector<std::unique_ptr<Nonlinearity>> maps);
  NarxModel(const NarxModel& other);
  NarxModel& operator=(const NarxModel& other);
  NarxModel(NarxModel&&) = default;
  NarxModel& operator=(NarxModel&&) = default;

  ModelStructure structure() const { return structure_; }
  double sample_time_s() const { return sample_time_s_; }
  const std::vector<Channel>& inputs() const { return inputs_; }
  const std::vector<Channel>& outputs() const { return outputs_; }
  int ny() const { return static_cast<int>(outputs_.size()); }
  int nu() const { return static_cast<int>(inputs_.size()); }
  const NarxOrders& orders() const { return orders_; }
  const RegressorLayout& layout() const { return layout_; }
  const Nonlinearity& map(int output) const { return *maps_[static_cast<std::size_t>(output)]; }
  Nonlinearity& mutable_map(int output) { return *maps_[static_cast<std::size_t>(output)]; }
  int num_parameters() const;
  /// e.g. "narx wavenet 77/87 units, na=[1 0; 0 1] nb=[2 2; 2 2] nk=[1 0; 0 1]"
  std::string Describe() const;

  /// One-step-ahead prediction from measured inputs and outputs (N x ny).
  Eigen::MatrixXd Predict(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y) const;
  /// Free-run simulation from inputs; the first max_lag rows of y_initial are
  /// the initial conditions (y_initial needs at least that many rows). When
  /// `stop` is given, the run ends at the first sample outside it (that and
  /// all later rows are NaN) and *diverged, if given, is set.
  Eigen::MatrixXd Simulate(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial,
                           const OutputEnvelope* stop = nullptr, bool* diverged = nullptr) const;
  /// The free run as the closed-loop plant runs the model (`ModelPlant`, model/plant.h):
  /// each command is held over one sample, so when y(t) is computed the newest command
  /// is u(t-1) and a direct (nk = 0) input term reads it in place of u(t); the other
  /// terms read what Simulate reads. Row t of `u` is the command applied from t on (the
  /// recording convention of docs/data.md); u(-1), needed only when max_lag = 0, is 0
  /// (from rest, as the plant). Equal to Simulate without direct input terms.
  Eigen::MatrixXd SimulateHeld(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial,
                               const OutputEnvelope* stop = nullptr,
                               bool* diverged = nullptr) const;
  /// True when some output has an input term of lag 0 (nk = 0): then SimulateHeld and
  /// Simulate differ.
  bool has_direct_input_terms() const;

  /// The envelope of the estimation outputs (empty for models from files that
  /// do not carry one).
  const OutputEnvelope& envelope() const { return envelope_; }
  void set_envelope(OutputEnvelope e) { envelope_ = std::move(e); }
  const OutputLimits& limits() const { return limits_; }
  void set_limits(OutputLimits l) { limits_ = std::move(l); }

 private:
  Eigen::MatrixXd FreeRun(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial, bool held,
                          const OutputEnvelope* stop, bool* diverged) const;

  ModelStructure structure_ = ModelStructure::kNarx;
  double sample_time_s_ = 0.0;
  std::vector<Channel> inputs_;
  std::vector<Channel> outputs_;
  NarxOrders orders_;
  RegressorLayout layout_;
  std::vector<std::unique_ptr<Nonlinearity>> maps_;
  OutputEnvelope envelope_;
  OutputLimits limits_;
};

std::string FormatOrderMatrix(const Eigen::MatrixXi& m);

}  // namespace ugv
