#include "ugv/sysid/narx/narx.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "ugv/core/error.h"

namespace ugv {

OutputLimits OutputLimits::RangeOf(const Dataset& data) {
  OutputLimits l;
  const OutputEnvelope e = OutputEnvelope::Around(data, 0.0);
  if (e.empty()) return l;
  l.lo = e.lo;
  l.hi = e.hi;
  return l;
}

OutputEnvelope OutputEnvelope::Around(const Dataset& data, double factor) {
  OutputEnvelope e;
  e.lo = Eigen::VectorXd::Constant(data.ny(), std::numeric_limits<double>::infinity());
  e.hi = -e.lo;
  for (const auto& x : data.experiments())
    for (int i = 0; i < data.ny(); ++i) {
      if (x.y.rows() == 0) continue;
      e.lo[i] = std::min(e.lo[i], x.y.col(i).minCoeff());
      e.hi[i] = std::max(e.hi[i], x.y.col(i).maxCoeff());
    }
  for (int i = 0; i < data.ny(); ++i) {
    if (!(e.lo[i] <= e.hi[i])) return {};  // no samples
    // A constant output still gets a band of its own magnitude (or of 1).
    const double r = std::max(e.hi[i] - e.lo[i], 1e-9 * std::max(1.0, std::abs(e.hi[i])));
    e.lo[i] -= factor * r;
    e.hi[i] += factor * r;
  }
  return e;
}

NarxModel::NarxModel(ModelStructure structure, double sample_time_s, std::vector<Channel> inputs,
                     std::vector<Channel> outputs, NarxOrders orders,
                     std::vector<std::unique_ptr<Nonlinearity>> maps)
    : structure_(structure),
      sample_time_s_(sample_time_s),
      inputs_(std::move(inputs)),
      outputs_(std::move(outputs)),
      orders_(std::move(orders)),
      maps_(std::move(maps)) {
  ValidateOrders(orders_, ny(), nu());
  layout_ = RegressorLayout(orders_);
  if (maps_.size() != outputs_.size())
    throw InputError(
        fmt::format("model has {} outputs but {} nonlinearities", outputs_.size(), maps_.size()));
  for (int i = 0; i < ny(); ++i)
    if (!maps_[static_cast<std::size_t>(i)] ||
        maps_[static_cast<std::size_t>(i)]->input_dim() != layout_.dim(i))
      throw InputError(fmt::format(
          "output {}: nonlinearity expects {} regressors, the orders give {}", i + 1,
          maps_[static_cast<std::size_t>(i)] ? maps_[static_cast<std::size_t>(i)]->input_dim() : 0,
          layout_.dim(i)));
}

NarxModel::NarxModel(const NarxModel& other)
    : structure_(other.structure_),
      sample_time_s_(other.sample_time_s_),
      inputs_(other.inputs_),
      outputs_(other.outputs_),
      orders_(other.orders_),
      layout_(other.layout_),
      envelope_(other.envelope_),
      limits_(other.limits_) {
  for (const auto& m : other.maps_) maps_.push_back(m->Clone());
}

NarxModel& NarxModel::operator=(const NarxModel& other) {
  if (this != &other) *this = NarxModel(other);
  return *this;
}

int NarxModel::num_parameters() const {
  int n = 0;
  for (const auto& m : maps_) n += m->num_parameters();
  return n;
}

std::string FormatOrderMatrix(const Eigen::MatrixXi& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    if (r) s += "; ";
    for (Eigen::Index c = 0; c < m.cols(); ++c) s += fmt::format("{}{}", c ? " " : "", m(r, c));
  }
  return s + "]";
}

std::string NarxModel::Describe() const {
  std::string maps;
  for (const auto& m : maps_) maps += (maps.empty() ? "" : " | ") + m->Describe();
  return fmt::format(
      "{} ({}), na={} nb={} nk={}", structure_ == ModelStructure::kArx ? "arx" : "narx", maps,
      FormatOrderMatrix(orders_.na), FormatOrderMatrix(orders_.nb), FormatOrderMatrix(orders_.nk));
}

namespace {
// Gathers phi_i(t) from the output history `ysrc` and the inputs.
// `held`: a lag-0 input term reads the held command u(t-1) (0 before the first sample),
// as ModelPlant::Step does.
void Gather(const std::vector<RegressorTerm>& terms, const Eigen::MatrixXd& u,
            const Eigen::MatrixXd& ysrc, Eigen::Index t, double* x, bool held = false) {
  for (std::size_t c = 0; c < terms.size(); ++c) {
    const auto& term = terms[c];
    if (term.is_output) {
      x[c] = ysrc(t - term.lag, term.channel);
    } else if (held && term.lag == 0) {
      x[c] = t >= 1 ? u(t - 1, term.channel) : 0.0;
    } else {
      x[c] = u(t - term.lag, term.channel);
    }
  }
}
}  // namespace

Eigen::MatrixXd NarxModel::Predict(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y) const {
  UGV_DEMAND(u.rows() == y.rows() && u.cols() == nu() && y.cols() == ny());
  Eigen::MatrixXd yhat = y;
  std::vector<double> x(64);
  for (int i = 0; i < ny(); ++i) {
    const auto& terms = layout_.terms(i);
    x.resize(terms.size());
    for (Eigen::Index t = layout_.max_lag(); t < y.rows(); ++t) {
      Gather(terms, u, y, t, x.data());
      yhat(t, i) = limits_.Apply(i, maps_[static_cast<std::size_t>(i)]->Evaluate(x.data()));
    }
  }
  return yhat;
}

Eigen::MatrixXd NarxModel::Simulate(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial,
                                    const OutputEnvelope* stop, bool* diverged) const {
  return FreeRun(u, y_initial, false, stop, diverged);
}

Eigen::MatrixXd NarxModel::SimulateHeld(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial,
                                        const OutputEnvelope* stop, bool* diverged) const {
  return FreeRun(u, y_initial, has_direct_input_terms(), stop, diverged);
}

bool NarxModel::has_direct_input_terms() const {
  for (int i = 0; i < ny(); ++i)
    for (const auto& term : layout_.terms(i))
      if (!term.is_output && term.lag == 0) return true;
  return false;
}

Eigen::MatrixXd NarxModel::FreeRun(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y_initial,
                                   bool held, const OutputEnvelope* stop, bool* diverged) const {
  UGV_DEMAND(u.cols() == nu() && y_initial.cols() == ny());
  const Eigen::Index lag = layout_.max_lag();
  UGV_DEMAND(y_initial.rows() >= std::min<Eigen::Index>(lag, u.rows()));
  Eigen::MatrixXd yhat = Eigen::MatrixXd::Zero(u.rows(), ny());
  const Eigen::Index init = std::min<Eigen::Index>(lag, u.rows());
  yhat.topRows(init) = y_initial.topRows(init);
  if (diverged) *diverged = false;
  std::vector<double> x;
  for (Eigen::Index t = lag; t < u.rows(); ++t)
    for (int i = 0; i < ny(); ++i) {
      const auto& terms = layout_.terms(i);
      x.resize(terms.size());
      Gather(terms, u, yhat, t, x.data(), held);
      const double v = limits_.Apply(i, maps_[static_cast<std::size_t>(i)]->Evaluate(x.data()));
      yhat(t, i) = v;
      if (stop && !stop->Contains(i, v)) {
        yhat.bottomRows(u.rows() - t).setConstant(std::numeric_limits<double>::quiet_NaN());
        if (diverged) *diverged = true;
        return yhat;
      }
    }
  return yhat;
}

}  // namespace ugv
