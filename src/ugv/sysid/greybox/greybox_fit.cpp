#include "ugv/sysid/greybox/greybox_fit.h"

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "ugv/core/rng.h"
#include "ugv/sysid/narx/lm_run.h"

namespace ugv {
namespace {

/// Starts after the first: every free parameter times a log-uniform factor in [1/3, 3].
constexpr double kStartSpread = 3.0;

/// What every window's residual needs to know about the model and the data.
struct FitContext {
  const GreyboxModel* model;
  std::vector<int> free;        ///< indices of the free parameters
  Eigen::VectorXd values;       ///< all parameter values (fixed ones read from here)
  Eigen::VectorXd weight;       ///< 1 / s_i per output
  Eigen::VectorXd state_scale;  ///< per state
};

/// Weighted free-run residuals of one window [begin, end) of an experiment
/// (greybox_fit.h): blocks [theta_free]?, x_start, [next node].
class WindowResidual {
 public:
  WindowResidual(const FitContext* c, const Experiment* e, Eigen::Index begin, Eigen::Index end,
                 bool has_theta, bool has_next)
      : c_(c), e_(e), begin_(begin), end_(end), has_theta_(has_theta), has_next_(has_next) {
    last_ = std::min(end_, e_->samples() - 1);
    continuity_ = std::sqrt(static_cast<double>(end_ - begin_));
  }

  int num_residuals() const {
    const int ny = c_->model->ny(), nx = c_->model->nx();
    return ny * static_cast<int>((begin_ == 0 ? 1 : 0) + last_ - begin_) + (has_next_ ? nx : 0);
  }

  template <typename T>
  bool operator()(T const* const* blocks, T* r) const {
    const GreyboxModel& m = *c_->model;
    const GreyboxStructure& s = m.structure();
    const int nx = m.nx(), ny = m.ny(), nu = m.nu();
    const auto P = static_cast<std::size_t>(c_->values.size());
    std::vector<T> p(P);
    for (std::size_t k = 0; k < P; ++k) p[k] = T(c_->values[static_cast<Eigen::Index>(k)]);
    int b = 0;
    if (has_theta_) {
      for (std::size_t j = 0; j < c_->free.size(); ++j)
        p[static_cast<std::size_t>(c_->free[j])] = blocks[0][j];
      b = 1;
    }
    std::array<T, kGreyboxMaxStates> x, y;
    std::array<double, kGreyboxMaxStates> u{};
    for (int i = 0; i < nx; ++i) x[static_cast<std::size_t>(i)] = blocks[b][i];
    const T* next = has_next_ ? blocks[b + 1] : nullptr;
    const bool avg = s.output_averaged();
    int at = 0;
    auto score = [&](Eigen::Index k) {
      for (int j = 0; j < ny; ++j) {
        r[at] = (y[static_cast<std::size_t>(j)] - e_->y(k, j)) * c_->weight[j];
        ++at;
      }
    };
    if (begin_ == 0) {
      for (int q = 0; q < nu; ++q) u[static_cast<std::size_t>(q)] = e_->u(0, q);
      s.Output(x.data(), u.data(), p.data(), y.data());
      score(0);
    }
    for (Eigen::Index k = begin_; k < end_; ++k) {
      if (k + 1 >= e_->samples()) break;
      for (int q = 0; q < nu; ++q) u[static_cast<std::size_t>(q)] = e_->u(k, q);
      GreyboxAdvance(s, nx, ny, m.substeps(), m.sample_time_s(), x.data(), u.data(), p.data(),
                     x.data(), avg ? y.data() : nullptr);
      if (!avg) s.Output(x.data(), u.data(), p.data(), y.data());
      score(k + 1);
    }
    if (has_next_)
      for (int i = 0; i < nx; ++i)
        r[at++] = (x[static_cast<std::size_t>(i)] - next[i]) * (continuity_ / c_->state_scale[i]);
    for (int k = 0; k < at; ++k) {
      using std::isfinite;
      if (!isfinite(r[k])) return false;
    }
    return true;
  }

 private:
  const FitContext* c_;
  const Experiment* e_;
  Eigen::Index begin_, end_, last_;
  bool has_theta_, has_next_;
  double continuity_;
};

using WindowCost = ceres::DynamicAutoDiffCostFunction<WindowResidual, kGreyboxJetStride>;

/// The ridge penalty (GreyboxFitOptions::penalty) on the free values:
/// residual r = sqrt(lambda_j) theta_j for every penalised free value j.
class PenaltyCost final : public ceres::CostFunction {
 public:
  PenaltyCost(int num_free, std::vector<std::pair<int, double>> terms) : terms_(std::move(terms)) {
    set_num_residuals(static_cast<int>(terms_.size()));
    mutable_parameter_block_sizes()->push_back(num_free);
  }
  bool Evaluate(double const* const* blocks, double* r, double** jacobians) const override {
    const int n = parameter_block_sizes()[0];
    for (std::size_t k = 0; k < terms_.size(); ++k)
      r[k] = terms_[k].second * blocks[0][terms_[k].first];
    if (jacobians && jacobians[0]) {
      std::fill(jacobians[0], jacobians[0] + terms_.size() * static_cast<std::size_t>(n), 0.0);
      for (std::size_t k = 0; k < terms_.size(); ++k)
        jacobians[0][k * static_cast<std::size_t>(n) + static_cast<std::size_t>(terms_[k].first)] =
            terms_[k].second;
    }
    return true;
  }

 private:
  std::vector<std::pair<int, double>> terms_;  ///< (index in the free values, sqrt(lambda))
};

/// Standard deviation of every output over all experiments (1 for a constant one).
Eigen::VectorXd OutputWeights(const Dataset& d) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d.ny()), sq = Eigen::VectorXd::Zero(d.ny());
  double n = 0.0;
  for (const auto& e : d.experiments()) {
    sum += e.y.colwise().sum().transpose();
    sq += e.y.array().square().colwise().sum().matrix().transpose();
    n += static_cast<double>(e.samples());
  }
  Eigen::VectorXd w(d.ny());
  for (int i = 0; i < d.ny(); ++i) {
    const double mean = sum[i] / n;
    const double var = std::max(0.0, sq[i] / n - mean * mean);
    w[i] = var > 0.0 ? 1.0 / std::sqrt(var) : 1.0;
  }
  return w;
}

FitContext MakeContext(const GreyboxModel& model, const Dataset& data) {
  FitContext c;
  c.model = &model;
  for (std::size_t k = 0; k < model.parameters().size(); ++k)
    if (!model.parameters()[k].fixed) c.free.push_back(static_cast<int>(k));
  c.values = model.values();
  c.weight = OutputWeights(data);
  c.state_scale.resize(model.nx());
  const auto states = model.structure().states();
  for (int i = 0; i < model.nx(); ++i) {
    const double sc = states[static_cast<std::size_t>(i)].scale;
    c.state_scale[i] = sc > 0.0 && std::isfinite(sc) ? sc : 1.0;
  }
  return c;
}

void CheckData(const GreyboxModel& model, const Dataset& data) {
  const std::string name = model.structure().name();
  if (data.nu() != model.nu() || data.ny() != model.ny())
    throw InputError(
        fmt::format("grey-box {}: the model has {} inputs and {} outputs, the data {} and {}", name,
                    model.nu(), model.ny(), data.nu(), data.ny()));
  if (std::fabs(data.sample_time_s() - model.sample_time_s()) > 1e-9 * model.sample_time_s())
    throw InputError(fmt::format("grey-box {}: the model's sample time is {} s, the data's {} s",
                                 name, model.sample_time_s(), data.sample_time_s()));
  if (data.empty()) throw InputError(fmt::format("grey-box {}: no experiments to fit", name));
  for (const auto& e : data.experiments())
    if (e.samples() < 2)
      throw InputError(
          fmt::format("grey-box {}: experiment '{}' has {} samples (at least 2 needed)", name,
                      e.name, e.samples()));
}

/// States x_0 .. x_{N-1} of the free run of experiment `e` from x0 with parameter values `p`.
Eigen::MatrixXd StateTrajectory(const GreyboxModel& m, const Eigen::VectorXd& p,
                                const Experiment& e, const Eigen::VectorXd& x0) {
  const int nx = m.nx();
  Eigen::MatrixXd xs(e.samples(), nx);
  std::array<double, kGreyboxMaxStates> x{}, u{};
  for (int i = 0; i < nx; ++i) x[static_cast<std::size_t>(i)] = x0[i];
  for (Eigen::Index t = 0; t < e.samples(); ++t) {
    for (int i = 0; i < nx; ++i) xs(t, i) = x[static_cast<std::size_t>(i)];
    for (int q = 0; q < m.nu(); ++q) u[static_cast<std::size_t>(q)] = e.u(t, q);
    GreyboxAdvance(m.structure(), nx, m.ny(), m.substeps(), m.sample_time_s(), x.data(), u.data(),
                   p.data(), x.data(), static_cast<double*>(nullptr));
  }
  return xs;
}

}  // namespace

double StudentT975(int dof) {
  constexpr double z = 1.959963984540054;
  if (dof <= 0) return std::numeric_limits<double>::infinity();
  const double n = dof, z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * n) + (5 * z5 + 16 * z3 + 3 * z) / (96 * n * n) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * n * n * n);
}

namespace {

// One fit: the free values (theta), the initial states (x0), the window
// schedule, and the shooting nodes of the problem being solved.
class GreyboxFitter {
 public:
  GreyboxFitter(GreyboxModel& model, const Dataset& data, const GreyboxFitOptions& options)
      : model_(model), data_(data), options_(options), ctx_(MakeContext(model, data)) {
    nx_ = model.nx();
    fit_x0_ = model.initial_states() == InitialStates::kFit;
    theta_.resize(static_cast<Eigen::Index>(ctx_.free.size()));
    for (std::size_t j = 0; j < ctx_.free.size(); ++j)
      theta_[static_cast<Eigen::Index>(j)] = ctx_.values[ctx_.free[j]];
    has_theta_ = theta_.size() > 0;
    for (std::size_t j = 0; j < ctx_.free.size(); ++j) {
      const auto k = static_cast<std::size_t>(ctx_.free[j]);
      if (k < options.penalty.size() && options.penalty[k] > 0.0)
        penalty_.emplace_back(static_cast<int>(j), std::sqrt(options.penalty[k]));
    }
    // Initial state of every experiment, in data order.
    for (const auto& e : data.experiments()) x0_.push_back(model.FitStartState(e));
    schedule_ = options.windows;
    if (schedule_.empty()) schedule_ = DefaultWindowSchedule(data, 0);
    if (schedule_.back() != 0) schedule_.push_back(0);  // the last stage is the free-run criterion
  }

  GreyboxFitSummary Run();

 private:
  std::size_t ExperimentIndex(const Experiment* e) const {
    return static_cast<std::size_t>(e - data_.experiments().data());
  }
  void SetBounds(ceres::Problem& problem) {
    for (std::size_t j = 0; j < ctx_.free.size(); ++j) {
      const auto& p = model_.parameters()[static_cast<std::size_t>(ctx_.free[j])];
      if (std::isfinite(p.lower))
        problem.SetParameterLowerBound(theta_.data(), static_cast<int>(j), p.lower);
      if (std::isfinite(p.upper))
        problem.SetParameterUpperBound(theta_.data(), static_cast<int>(j), p.upper);
    }
  }
  std::vector<double*> StartNodes(const std::vector<ShootingWindow>& windows);
  void Build(ceres::Problem& problem, int length);
  void RunSchedule(GreyboxFitSummary& out);
  void DrawStart(Rng& rng, const Eigen::VectorXd& theta_start);
  void Estimate();
  void EstimateCovariance(ceres::Problem& problem, GreyboxEstimate& est);

  GreyboxModel& model_;
  const Dataset& data_;
  const GreyboxFitOptions& options_;
  FitContext ctx_;
  int nx_ = 0;
  bool fit_x0_ = false;
  bool has_theta_ = false;
  Eigen::VectorXd theta_;
  std::vector<Eigen::VectorXd> x0_;
  std::vector<int> schedule_;
  std::vector<std::pair<int, double>> penalty_;  ///< (free index, sqrt(lambda))
  // The cost functions own their functors; the problem owns the cost functions.
  std::vector<std::unique_ptr<Eigen::VectorXd>> nodes_;
};

// The start of every window: an experiment's initial state, or a shooting
// node started on the free run of the current parameters from it: continuous
// at first, so that the nodes only add freedom (states that are not measured
// have no better start).
std::vector<double*> GreyboxFitter::StartNodes(const std::vector<ShootingWindow>& windows) {
  nodes_.clear();
  std::vector<double*> start(windows.size(), nullptr);
  ctx_.values = model_.values();
  for (std::size_t j = 0; j < ctx_.free.size(); ++j)
    ctx_.values[ctx_.free[j]] = theta_[static_cast<Eigen::Index>(j)];
  std::vector<Eigen::MatrixXd> states(data_.experiments().size());
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const ShootingWindow& win = windows[w];
    const std::size_t k = ExperimentIndex(win.e);
    if (win.begin == 0) {
      start[w] = x0_[k].data();
      continue;
    }
    if (states[k].size() == 0) states[k] = StateTrajectory(model_, ctx_.values, *win.e, x0_[k]);
    auto node = std::make_unique<Eigen::VectorXd>(states[k].row(win.begin).transpose());
    if (!node->allFinite())  // a diverged free run: start from the data instead
      model_.structure().InitialState(Eigen::VectorXd(win.e->y.row(win.begin).transpose()).data(),
                                      Eigen::VectorXd(win.e->u.row(win.begin).transpose()).data(),
                                      ctx_.values.data(), node->data());
    start[w] = node->data();
    nodes_.push_back(std::move(node));
  }
  return start;
}

void GreyboxFitter::Build(ceres::Problem& problem, int length) {
  const std::vector<ShootingWindow> windows = ShootingWindows(data_, 0, length);
  const std::vector<double*> start = StartNodes(windows);
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const ShootingWindow& win = windows[w];
    const bool has_next = w + 1 < windows.size() && windows[w + 1].e == win.e;
    auto* functor = new WindowResidual(&ctx_, win.e, win.begin, win.end, has_theta_, has_next);
    auto* cost = new WindowCost(functor);
    std::vector<double*> blocks;
    if (has_theta_) {
      cost->AddParameterBlock(static_cast<int>(theta_.size()));
      blocks.push_back(theta_.data());
    }
    cost->AddParameterBlock(nx_);
    blocks.push_back(start[w]);
    if (has_next) {
      cost->AddParameterBlock(nx_);
      blocks.push_back(start[w + 1]);
    }
    cost->SetNumResiduals(functor->num_residuals());
    problem.AddResidualBlock(cost, nullptr, blocks);
    if (win.begin == 0 && !fit_x0_) problem.SetParameterBlockConstant(start[w]);
  }
  if (has_theta_ && !penalty_.empty())
    problem.AddResidualBlock(new PenaltyCost(static_cast<int>(theta_.size()), penalty_), nullptr,
                             theta_.data());
  if (has_theta_) SetBounds(problem);
}

// One start: the whole schedule from the current theta and x0.
void GreyboxFitter::RunSchedule(GreyboxFitSummary& out) {
  bool first = true;
  for (int length : schedule_) {
    if (options_.lm.interrupt && options_.lm.interrupt->load()) break;
    if (!has_theta_ && !fit_x0_) break;  // nothing to estimate
    ceres::Problem problem;
    Build(problem, length);
    LmMonitor monitor("greybox", 0, options_.lm);
    const RefineResult r =
        RunLm(problem, options_.lm.max_iterations, options_.lm.threads, &monitor);
    if (first) out.lm.initial_cost = r.initial_cost;
    first = false;
    out.lm.final_cost = r.final_cost;
    out.lm.iterations += std::max(0, r.iterations);
    out.lm.termination = r.termination;
    out.lm.interrupted = out.lm.interrupted || r.interrupted;
    out.stages.push_back(fmt::format("{}: {} iterations, cost {:.6g} -> {:.6g}: {}",
                                     length > 0 ? fmt::format("windows of {} samples", length)
                                                : std::string("whole experiments"),
                                     std::max(0, r.iterations), r.initial_cost, r.final_cost,
                                     r.termination));
  }
}

// A further start: every free value times a log-uniform factor (uniform
// within finite bounds for a value of 0), clamped to its bounds.
void GreyboxFitter::DrawStart(Rng& rng, const Eigen::VectorXd& theta_start) {
  for (std::size_t j = 0; j < ctx_.free.size(); ++j) {
    const auto& p = model_.parameters()[static_cast<std::size_t>(ctx_.free[j])];
    const double v = theta_start[static_cast<Eigen::Index>(j)];
    double next = v * std::exp(rng.Uniform(-std::log(kStartSpread), std::log(kStartSpread)));
    if (v == 0.0 && std::isfinite(p.lower) && std::isfinite(p.upper))
      next = rng.Uniform(p.lower, p.upper);
    theta_[static_cast<Eigen::Index>(j)] = std::clamp(next, p.lower, p.upper);
  }
}

GreyboxFitSummary GreyboxFitter::Run() {
  const Eigen::VectorXd theta_start = theta_;
  const std::vector<Eigen::VectorXd> x0_start = x0_;
  GreyboxFitSummary out;
  RunSchedule(out);
  out.best_start = 1;
  Rng rng(options_.seed);
  for (int start = 1; start < options_.starts && has_theta_; ++start) {
    if (options_.lm.interrupt && options_.lm.interrupt->load()) break;
    const Eigen::VectorXd best_theta = theta_;
    const std::vector<Eigen::VectorXd> best_x0 = x0_;
    x0_ = x0_start;
    DrawStart(rng, theta_start);
    GreyboxFitSummary candidate;
    RunSchedule(candidate);
    if (std::isfinite(candidate.lm.final_cost) && candidate.lm.final_cost < out.lm.final_cost) {
      out = std::move(candidate);
      out.best_start = start + 1;
    } else {
      theta_ = best_theta;
      x0_ = best_x0;
    }
  }
  for (std::size_t j = 0; j < ctx_.free.size(); ++j)
    model_.mutable_parameters()[static_cast<std::size_t>(ctx_.free[j])].value =
        theta_[static_cast<Eigen::Index>(j)];
  Estimate();
  return out;
}

// Uncertainty at the optimum of the free-run criterion.
void GreyboxFitter::Estimate() {
  GreyboxEstimate est;
  est.estimated = true;
  est.std_dev.assign(model_.parameters().size(), std::numeric_limits<double>::quiet_NaN());
  for (const auto& e : data_.experiments()) est.experiments.push_back(e.name);
  est.initial_states = x0_;
  ctx_.values = model_.values();
  ceres::Problem problem;
  Build(problem, 0);
  EstimateCovariance(problem, est);
  model_.mutable_estimate() = std::move(est);
}

void GreyboxFitter::EstimateCovariance(ceres::Problem& problem, GreyboxEstimate& est) {
  double cost = 0.0;
  ceres::CRSMatrix jacobian;
  const bool evaluated =
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &jacobian);
  const bool jacobian_finite = evaluated && std::isfinite(cost) &&
                               std::all_of(jacobian.values.begin(), jacobian.values.end(),
                                           [](double v) { return std::isfinite(v); });
  // The data's residuals alone: the penalty is a prior, not a measurement.
  double penalty_cost = 0.0;
  for (const auto& [j, w] : penalty_) penalty_cost += 0.5 * std::pow(w * theta_[j], 2);
  const int n_res = problem.NumResiduals() - static_cast<int>(penalty_.size());
  const int d =
      static_cast<int>(theta_.size()) + (fit_x0_ ? nx_ * static_cast<int>(x0_.size()) : 0);
  est.degrees_of_freedom = n_res - d;
  est.noise_variance = est.degrees_of_freedom > 0
                           ? 2.0 * std::max(0.0, cost - penalty_cost) / est.degrees_of_freedom
                           : 0.0;
  if (!has_theta_) {
    est.covariance = "no free parameters";
    return;
  }
  if (est.degrees_of_freedom <= 0) {
    est.covariance = fmt::format("not computed: {} residuals for {} estimated values", n_res, d);
    return;
  }
  if (!jacobian_finite) {
    // Ceres' dense SVD does not survive a NaN (it can crash): refuse first.
    est.covariance = "not computed: the free run's Jacobian at the optimum is not finite";
    return;
  }
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;
  co.min_reciprocal_condition_number = 1e-14;
  co.apply_loss_function = false;
  ceres::Covariance cov(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {theta_.data(), theta_.data()}};
  if (!cov.Compute(blocks, &problem)) {
    est.covariance =
        "not computed: the Jacobian is rank deficient (the data cannot tell some free "
        "parameters apart; fix some of them)";
    return;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> C(theta_.size(),
                                                                           theta_.size());
  cov.GetCovarianceBlock(theta_.data(), theta_.data(), C.data());
  for (std::size_t j = 0; j < ctx_.free.size(); ++j)
    est.std_dev[static_cast<std::size_t>(ctx_.free[j])] = std::sqrt(std::max(
        0.0, est.noise_variance * C(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j))));
  est.covariance = "ok";
}

}  // namespace

GreyboxFitSummary FitGreybox(GreyboxModel& model, const Dataset& data,
                             const GreyboxFitOptions& options) {
  CheckData(model, data);
  model.Validate("grey-box " + model.structure().name());
  return GreyboxFitter(model, data, options).Run();
}

Eigen::VectorXd GreyboxResiduals(const GreyboxModel& model, const Dataset& data,
                                 Eigen::MatrixXd* jacobian) {
  CheckData(model, data);
  FitContext ctx = MakeContext(model, data);
  Eigen::VectorXd theta(static_cast<Eigen::Index>(ctx.free.size()));
  for (std::size_t j = 0; j < ctx.free.size(); ++j)
    theta[static_cast<Eigen::Index>(j)] = ctx.values[ctx.free[j]];
  const bool has_theta = theta.size() > 0;
  Eigen::Index rows = 0;
  for (const auto& e : data.experiments()) rows += e.samples() * model.ny();
  Eigen::VectorXd r(rows);
  if (jacobian) jacobian->setZero(rows, theta.size());
  Eigen::Index at = 0;
  for (const auto& e : data.experiments()) {
    Eigen::VectorXd x0 = model.FitStartState(e);
    WindowResidual functor(&ctx, &e, 0, e.samples(), has_theta, false);
    WindowCost cost(&functor, ceres::DO_NOT_TAKE_OWNERSHIP);
    std::vector<double*> blocks;
    if (has_theta) {
      cost.AddParameterBlock(static_cast<int>(theta.size()));
      blocks.push_back(theta.data());
    }
    cost.AddParameterBlock(model.nx());
    blocks.push_back(x0.data());
    const int n = functor.num_residuals();
    cost.SetNumResiduals(n);
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(
        n, std::max<Eigen::Index>(1, theta.size()));
    std::vector<double*> jac_blocks(blocks.size(), nullptr);
    if (jacobian && has_theta) jac_blocks[0] = J.data();
    if (!cost.Evaluate(blocks.data(), r.data() + at, jacobian ? jac_blocks.data() : nullptr))
      throw InputError(fmt::format("grey-box {}: the free run of experiment '{}' is not finite",
                                   model.structure().name(), e.name));
    if (jacobian && has_theta) jacobian->middleRows(at, n) = J.leftCols(theta.size());
    at += n;
  }
  return r;
}

}  // namespace ugv
