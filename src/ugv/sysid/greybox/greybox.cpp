#include "ugv/sysid/greybox/greybox.h"

#include <fmt/format.h>

#include <cmath>

namespace ugv {

void GreyboxStructure::InitialState(const double* /*y0*/, const double* /*u0*/, const double* /*p*/,
                                    double* x0) const {
  const std::size_t n = states().size();
  for (std::size_t i = 0; i < n; ++i) x0[i] = 0.0;
}

const char* ToString(InitialStates s) {
  switch (s) {
    case InitialStates::kFixed:
      return "fixed";
    case InitialStates::kData:
      return "data";
    case InitialStates::kFit:
      return "fit";
  }
  return "?";
}

InitialStates ParseInitialStates(const std::string& text, const std::string& where) {
  for (InitialStates s : {InitialStates::kFixed, InitialStates::kData, InitialStates::kFit})
    if (text == ToString(s)) return s;
  throw InputError(fmt::format("{}: '{}' is not one of fixed, data, fit", where, text));
}

GreyboxModel::GreyboxModel(std::shared_ptr<const GreyboxStructure> structure, double sample_time_s,
                           std::vector<Channel> inputs, std::vector<Channel> outputs, int substeps)
    : structure_(std::move(structure)),
      ts_(sample_time_s),
      inputs_(std::move(inputs)),
      outputs_(std::move(outputs)) {
  UGV_DEMAND(structure_ != nullptr);
  const std::string name = structure_->name();
  if (!(ts_ > 0.0) || !std::isfinite(ts_))
    throw InputError(fmt::format("grey-box {}: the sample time must be > 0 (got {})", name, ts_));
  const auto want_u = structure_->inputs().size(), want_y = structure_->outputs().size();
  if (inputs_.size() != want_u || outputs_.size() != want_y)
    throw InputError(
        fmt::format("grey-box structure {} has {} inputs and {} outputs; the data has {} and {}",
                    name, want_u, want_y, inputs_.size(), outputs_.size()));
  nx_ = static_cast<int>(structure_->states().size());
  UGV_DEMAND(nx_ >= 1 && nx_ <= kGreyboxMaxStates && ny() <= kGreyboxMaxStates);
  params_ = structure_->parameters();
  x0_fixed_ = Eigen::VectorXd::Zero(nx_);
  set_substeps(substeps > 0 ? substeps : structure_->DefaultSubsteps(ts_));
}

void GreyboxModel::set_substeps(int m) {
  if (m < 1 || m > 100000)
    throw InputError(fmt::format("grey-box {}: substeps must be in 1 .. 100000 (got {})",
                                 structure_->name(), m));
  substeps_ = m;
}

int GreyboxModel::IndexOf(const std::string& name, const std::string& where) const {
  std::string names;
  for (std::size_t k = 0; k < params_.size(); ++k) {
    if (params_[k].name == name) return static_cast<int>(k);
    names += (names.empty() ? "" : ", ") + params_[k].name;
  }
  throw InputError(fmt::format("{}: '{}' is not a parameter of {} ({})", where, name,
                               structure_->name(), names));
}

Eigen::VectorXd GreyboxModel::values() const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(params_.size()));
  for (std::size_t k = 0; k < params_.size(); ++k)
    v[static_cast<Eigen::Index>(k)] = params_[k].value;
  return v;
}

int GreyboxModel::num_free() const {
  int n = 0;
  for (const auto& p : params_) n += p.fixed ? 0 : 1;
  return n;
}

void GreyboxModel::set_fixed_initial_state(Eigen::VectorXd x0) {
  if (x0.size() != nx_ || !x0.allFinite())
    throw InputError(fmt::format("grey-box {}: the fixed initial state needs {} finite values",
                                 structure_->name(), nx_));
  x0_fixed_ = std::move(x0);
}

void GreyboxModel::Validate(const std::string& where) const {
  for (const auto& p : params_) {
    if (!std::isfinite(p.value))
      throw InputError(fmt::format("{}: parameter {}: the value must be finite", where, p.name));
    if (std::isnan(p.lower) || std::isnan(p.upper) || p.lower > p.upper)
      throw InputError(fmt::format("{}: parameter {}: the bounds [{}, {}] are not lower <= upper",
                                   where, p.name, p.lower, p.upper));
    if (p.value < p.lower || p.value > p.upper)
      throw InputError(fmt::format("{}: parameter {} = {} {} is outside its bounds [{}, {}]", where,
                                   p.name, p.value, p.unit, p.lower, p.upper));
  }
}

Eigen::VectorXd GreyboxModel::InitialState(const Eigen::VectorXd& u0,
                                           const Eigen::VectorXd& y0) const {
  if (initial_states_ == InitialStates::kFixed) return x0_fixed_;
  UGV_DEMAND(u0.size() == nu() && y0.size() == ny());
  Eigen::VectorXd x0(nx_);
  const Eigen::VectorXd p = values();
  structure_->InitialState(y0.data(), u0.data(), p.data(), x0.data());
  return x0;
}

Eigen::VectorXd GreyboxModel::FitStartState(const Experiment& e) const {
  if (initial_states_ == InitialStates::kFit)
    for (std::size_t k = 0; k < estimate_.experiments.size() && k < estimate_.initial_states.size();
         ++k)
      if (estimate_.experiments[k] == e.name && estimate_.initial_states[k].size() == nx_)
        return estimate_.initial_states[k];
  return InitialState(e.u.row(0).transpose(), e.y.row(0).transpose());
}

Eigen::MatrixXd GreyboxModel::Simulate(const Eigen::MatrixXd& u, const Eigen::VectorXd& x0) const {
  UGV_DEMAND(u.cols() == nu() && x0.size() == nx_);
  const Eigen::Index n = u.rows();
  Eigen::MatrixXd y(n, ny());
  if (n == 0) return y;
  const Eigen::VectorXd p = values();
  const bool avg = structure_->output_averaged();
  std::array<double, kGreyboxMaxStates> x{}, yk{}, uk{};
  for (int i = 0; i < nx_; ++i) x[static_cast<std::size_t>(i)] = x0[i];
  for (int k = 0; k < nu(); ++k) uk[static_cast<std::size_t>(k)] = u(0, k);
  structure_->Output(x.data(), uk.data(), p.data(), yk.data());
  for (int j = 0; j < ny(); ++j) y(0, j) = yk[static_cast<std::size_t>(j)];
  for (Eigen::Index t = 1; t < n; ++t) {
    for (int k = 0; k < nu(); ++k) uk[static_cast<std::size_t>(k)] = u(t - 1, k);
    GreyboxAdvance(*structure_, nx_, ny(), substeps_, ts_, x.data(), uk.data(), p.data(), x.data(),
                   avg ? yk.data() : nullptr);
    if (!avg) structure_->Output(x.data(), uk.data(), p.data(), yk.data());
    for (int j = 0; j < ny(); ++j) y(t, j) = yk[static_cast<std::size_t>(j)];
  }
  return y;
}

Eigen::MatrixXd GreyboxModel::Simulate(const Experiment& e) const {
  if (e.samples() == 0) return Eigen::MatrixXd(0, ny());
  return Simulate(e.u, InitialState(e.u.row(0).transpose(), e.y.row(0).transpose()));
}

std::string GreyboxModel::Describe() const {
  return fmt::format("greybox {} ({} of {} parameters free, {} states, RK4 x{} per sample)",
                     structure_->name(), num_free(), params_.size(), nx_, substeps_);
}

}  // namespace ugv
