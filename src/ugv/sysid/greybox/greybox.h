#pragma once
// Grey-box models: physical ODEs with named parameters, as MATLAB's idnlgrey
// (docs/identification.md, "Grey-box models").
//
//   dx/dt = f(x, u, theta),    y = g(x, u, theta)
//
// x: n_x states, u: n_u inputs, theta: the parameters (each with a value,
// bounds [lower, upper], fixed or free, and a unit). A structure writes f and
// g once as templates over the scalar type T, instantiated for double (the
// free run, the plant) and for the Ceres Jet (exact derivatives by automatic
// differentiation in greybox_fit.h): see GreyboxEquations below.
//
// Discretisation, at the data's sample time Ts with the input held over each
// sample (zero-order hold, as on the robot): m classical Runge-Kutta steps of
// h = Ts / m per sample,
//
//   k1 = f(x, u),  k2 = f(x + h/2 k1, u),  k3 = f(x + h/2 k2, u),  k4 = f(x + h k3, u)
//   x <- x + h/6 (k1 + 2 k2 + 2 k3 + k4)                  (m times: x_k -> x_{k+1} under u_k)
//
// m is the structure's default_substeps() unless set per model. RK4 is
// stable for h |lambda| <~ 2.78 (lambda the fastest eigenvalue of df/dx), so a
// structure with stiff terms (friction smoothed near zero speed, traction
// slip) states its fastest time constant and chooses m accordingly.
//
// Outputs, sample k (the input u_{k-1} is the one held over the sample that
// ends at t_k; u_{-1} = u_0):
//
//   point:    y_k = g(x_k, u_{k-1})
//   averaged: y_k = 1/Ts  int_{t_{k-1}}^{t_k} g(x(t), u_{k-1}) dt,   y_0 = g(x_0, u_0)
//
// "averaged" is for sensors that integrate over the sample (an encoder's count
// difference over the period is the mean speed): the integral is the RK4
// quadrature of q' = g along the same stages, so it is exact to the order of
// the integration. A plant (greybox_file.h) steps the same way: Step(u) holds
// u over one sample and returns y of the new sample.

#include <ceres/jet.h>

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "ugv/core/error.h"
#include "ugv/sysid/data/dataset.h"

namespace ugv {

/// One named parameter of a structure. value in [lower, upper] (either bound
/// may be infinite); a fixed parameter keeps its value in a fit.
struct GreyboxParameter {
  std::string name;  ///< unique within the structure, e.g. "gear_efficiency_left"
  std::string unit;  ///< e.g. "N*m", "-" (dimensionless)
  double value = 0.0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  bool fixed = false;
  std::string description;  ///< one line: what it is and where its default comes from
};

/// A state of a structure; `scale` is its typical magnitude (in its unit), used
/// to weigh state mismatches of multiple shooting (greybox_fit.h).
struct GreyboxState {
  std::string name;
  std::string unit;
  double scale = 1.0;
};

/// Number of derivatives carried per automatic-differentiation pass.
inline constexpr int kGreyboxJetStride = 8;
using GreyboxJet = ceres::Jet<double, kGreyboxJetStride>;
/// States and outputs of a structure are at most this many (fixed-size scratch).
inline constexpr int kGreyboxMaxStates = 16;

/// A grey-box model structure: its equations and its parameters' defaults.
/// Implement it through GreyboxEquations (the equations written once).
class GreyboxStructure {
 public:
  virtual ~GreyboxStructure() = default;
  /// Registry name ("devastator-tracks").
  virtual std::string name() const = 0;
  /// One line for help texts.
  virtual std::string summary() const = 0;
  /// The input and output channels the equations read and produce, in order
  /// (their names and units are the defaults of a CSV's columns).
  virtual std::vector<Channel> inputs() const = 0;
  virtual std::vector<Channel> outputs() const = 0;
  virtual std::vector<GreyboxState> states() const = 0;
  /// The parameters with their default values, bounds and fixed flags.
  virtual std::vector<GreyboxParameter> parameters() const = 0;
  /// RK4 steps per sample at sample time `ts_s` (stability, see above).
  virtual int DefaultSubsteps(double ts_s) const = 0;
  virtual bool output_averaged() const { return false; }
  /// The state at an experiment's start estimated from its first sample
  /// (initial states "data"): states that are outputs from y0, the others
  /// from what the structure knows (e.g. a tank at equilibrium). Default: zero.
  virtual void InitialState(const double* y0, const double* u0, const double* p, double* x0) const;

  virtual void Derivative(const double* x, const double* u, const double* p, double* dx) const = 0;
  virtual void Derivative(const GreyboxJet* x, const double* u, const GreyboxJet* p,
                          GreyboxJet* dx) const = 0;
  virtual void Output(const double* x, const double* u, const double* p, double* y) const = 0;
  virtual void Output(const GreyboxJet* x, const double* u, const GreyboxJet* p,
                      GreyboxJet* y) const = 0;
};

/// Implements the virtual equations of a structure from its templates:
///
///   class MyTank final : public GreyboxEquations<MyTank> {
///    public:
///     template <typename T> void f(const T* x, const double* u, const T* p, T* dx) const;
///     template <typename T> void g(const T* x, const double* u, const T* p, T* y) const;
///     ... name(), summary(), inputs(), outputs(), states(), parameters(), DefaultSubsteps()
///   };
///
/// Inside f and g use unqualified math (`using std::sqrt;` then `sqrt(x[0])`) so
/// that the Jet overloads are found.
template <class Derived>
class GreyboxEquations : public GreyboxStructure {
 public:
  void Derivative(const double* x, const double* u, const double* p, double* dx) const final {
    static_cast<const Derived*>(this)->f(x, u, p, dx);
  }
  void Derivative(const GreyboxJet* x, const double* u, const GreyboxJet* p,
                  GreyboxJet* dx) const final {
    static_cast<const Derived*>(this)->f(x, u, p, dx);
  }
  void Output(const double* x, const double* u, const double* p, double* y) const final {
    static_cast<const Derived*>(this)->g(x, u, p, y);
  }
  void Output(const GreyboxJet* x, const double* u, const GreyboxJet* p,
              GreyboxJet* y) const final {
    static_cast<const Derived*>(this)->g(x, u, p, y);
  }
};

/// One sample of the discretisation above: x (n_x) -> x_next under the held
/// input u, with m RK4 steps of h = ts / m; when `y_avg` is given, also the
/// averaged output over the sample (n_y). x and x_next may alias.
template <typename T>
void GreyboxAdvance(const GreyboxStructure& s, int nx, int ny, int m, double ts, const T* x,
                    const double* u, const T* p, T* x_next, T* y_avg) {
  std::array<T, kGreyboxMaxStates> xs, xt, k1, k2, k3, k4, g1, g2, g3, g4, q;
  for (int i = 0; i < nx; ++i) xs[i] = x[i];
  for (int j = 0; j < ny; ++j) q[j] = T(0.0);
  const double h = ts / m;
  for (int step = 0; step < m; ++step) {
    s.Derivative(xs.data(), u, p, k1.data());
    if (y_avg) s.Output(xs.data(), u, p, g1.data());
    for (int i = 0; i < nx; ++i) xt[i] = xs[i] + (0.5 * h) * k1[i];
    s.Derivative(xt.data(), u, p, k2.data());
    if (y_avg) s.Output(xt.data(), u, p, g2.data());
    for (int i = 0; i < nx; ++i) xt[i] = xs[i] + (0.5 * h) * k2[i];
    s.Derivative(xt.data(), u, p, k3.data());
    if (y_avg) s.Output(xt.data(), u, p, g3.data());
    for (int i = 0; i < nx; ++i) xt[i] = xs[i] + h * k3[i];
    s.Derivative(xt.data(), u, p, k4.data());
    if (y_avg) s.Output(xt.data(), u, p, g4.data());
    for (int i = 0; i < nx; ++i) xs[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (y_avg)
      for (int j = 0; j < ny; ++j) q[j] += (h / 6.0) * (g1[j] + 2.0 * g2[j] + 2.0 * g3[j] + g4[j]);
  }
  for (int i = 0; i < nx; ++i) x_next[i] = xs[i];
  if (y_avg)
    for (int j = 0; j < ny; ++j) y_avg[j] = q[j] / ts;
}

/// How an experiment's initial state is set.
enum class InitialStates {
  kFixed,  ///< the model's fixed initial state (zero unless set: at rest)
  kData,   ///< from the first sample (GreyboxStructure::InitialState)
  kFit,    ///< estimated per experiment (started from the data); unseen data: from the data
};
const char* ToString(InitialStates s);
/// "fixed", "data" or "fit"; throws InputError naming `where` otherwise.
InitialStates ParseInitialStates(const std::string& text, const std::string& where);

/// What an identification adds to a model (informative; also in the file).
struct GreyboxEstimate {
  bool estimated = false;
  std::vector<double> std_dev;                  ///< per parameter; NaN for fixed or not estimable
  double noise_variance = 0.0;                  ///< of the weighted residuals at the optimum
  int degrees_of_freedom = 0;                   ///< residuals minus estimated parameters
  std::string covariance;                       ///< "ok" or why no intervals could be computed
  std::vector<std::string> experiments;         ///< names, for initial_states
  std::vector<Eigen::VectorXd> initial_states;  ///< per estimation experiment
};

/// A structure with parameter values at a sample time, for data with given
/// channels. Copyable; the structure is shared.
class GreyboxModel {
 public:
  GreyboxModel() = default;
  /// Parameters at the structure's defaults; substeps 0: DefaultSubsteps(ts).
  /// Throws InputError unless the channel counts match the structure's.
  GreyboxModel(std::shared_ptr<const GreyboxStructure> structure, double sample_time_s,
               std::vector<Channel> inputs, std::vector<Channel> outputs, int substeps = 0);

  const GreyboxStructure& structure() const { return *structure_; }
  std::shared_ptr<const GreyboxStructure> shared_structure() const { return structure_; }
  double sample_time_s() const { return ts_; }
  const std::vector<Channel>& inputs() const { return inputs_; }
  const std::vector<Channel>& outputs() const { return outputs_; }
  int nx() const { return nx_; }
  int nu() const { return static_cast<int>(inputs_.size()); }
  int ny() const { return static_cast<int>(outputs_.size()); }
  int substeps() const { return substeps_; }
  void set_substeps(int m);

  const std::vector<GreyboxParameter>& parameters() const { return params_; }
  std::vector<GreyboxParameter>& mutable_parameters() { return params_; }
  /// Index of the parameter called `name`; throws InputError naming `where`
  /// and the structure's parameters when there is none.
  int IndexOf(const std::string& name, const std::string& where) const;
  Eigen::VectorXd values() const;
  int num_free() const;

  InitialStates initial_states() const { return initial_states_; }
  void set_initial_states(InitialStates s) { initial_states_ = s; }
  const Eigen::VectorXd& fixed_initial_state() const { return x0_fixed_; }
  void set_fixed_initial_state(Eigen::VectorXd x0);

  const GreyboxEstimate& estimate() const { return estimate_; }
  GreyboxEstimate& mutable_estimate() { return estimate_; }

  /// Throws InputError naming `where` and the parameter for a non-finite
  /// value, lower > upper, or a value outside [lower, upper].
  void Validate(const std::string& where) const;

  /// The initial state of an experiment that starts with (u0, y0): the fixed
  /// one (kFixed), else from the data (kData and kFit: unseen data).
  Eigen::VectorXd InitialState(const Eigen::VectorXd& u0, const Eigen::VectorXd& y0) const;
  /// Free run over the inputs `u` (N x n_u) from x0: N x n_y outputs.
  /// Non-finite outputs are returned as they come (the caller judges them).
  Eigen::MatrixXd Simulate(const Eigen::MatrixXd& u, const Eigen::VectorXd& x0) const;
  /// Simulate from the initial state of the experiment (InitialState).
  Eigen::MatrixXd Simulate(const Experiment& e) const;
  /// The state a fit starts (and, after it, ends) experiment `e` from: with
  /// initial states kFit the one estimated for the estimation experiment of
  /// that name, when there is one; otherwise InitialState.
  Eigen::VectorXd FitStartState(const Experiment& e) const;

  /// "greybox devastator-tracks (11 of 26 parameters free, RK4 x20)".
  std::string Describe() const;

 private:
  std::shared_ptr<const GreyboxStructure> structure_;
  double ts_ = 0.0;
  std::vector<Channel> inputs_, outputs_;
  int nx_ = 0;
  int substeps_ = 1;
  std::vector<GreyboxParameter> params_;
  InitialStates initial_states_ = InitialStates::kData;
  Eigen::VectorXd x0_fixed_;
  GreyboxEstimate estimate_;
};

/// Smooth approximations used by structures for stiff or non-smooth physics
/// (documented where used). SmoothAbs(x, e) = sqrt(x^2 + e^2) - e (0 at 0, |x| - e far away);
/// SmoothPositive(x, e) = (x + sqrt(x^2 + e^2)) / 2 (max(x, 0) smoothed over e).
template <typename T>
T SmoothAbs(const T& x, double e) {
  using std::sqrt;
  return sqrt(x * x + e * e) - e;
}
template <typename T>
T SmoothPositive(const T& x, double e) {
  using std::sqrt;
  return 0.5 * (x + sqrt(x * x + e * e));
}

/// True when `v` carries no derivative: a double, or the Jet of a fixed
/// parameter. A structure may take a shortcut at a parameter's neutral value
/// (sqrt for an exponent of 1/2) only then, and only if the shortcut gives
/// the general formula's value: a branch on the value alone drops the
/// derivative of a free parameter that starts there, and with more than
/// kGreyboxJetStride free parameters the derivative passes must all see
/// the same model.
inline bool GreyboxConstant(double) { return true; }
inline bool GreyboxConstant(const GreyboxJet& v) { return v.v.isZero(0.0); }

}  // namespace ugv
