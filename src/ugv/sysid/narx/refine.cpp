#include "ugv/sysid/narx/refine.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/sysid/narx/lm_run.h"
#include "ugv/sysid/narx/normal_lm.h"

namespace ugv {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

bool Interrupted(const std::atomic<bool>* f) { return f && f->load(); }

/// Residuals y(t) - F(phi(t); theta) of a block of rows (focus prediction).
class PredictionCost final : public ceres::CostFunction {
 public:
  PredictionCost(const Nonlinearity* f, const RowMatrix* X, const Eigen::VectorXd* y,
                 Eigen::Index begin, int count)
      : f_(f), X_(X), y_(y), begin_(begin) {
    set_num_residuals(count);
    mutable_parameter_block_sizes()->push_back(f->num_parameters());
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int p = f_->num_parameters();
    double* J = jacobians ? jacobians[0] : nullptr;
    for (int r = 0; r < num_residuals(); ++r) {
      const Eigen::Index row = begin_ + r;
      double* jrow = J ? J + static_cast<std::ptrdiff_t>(r) * p : nullptr;
      residuals[r] = (*y_)(row)-f_->Evaluate(parameters[0], X_->row(row).data(), jrow, nullptr);
      if (!std::isfinite(residuals[r])) return false;
      if (jrow)
        for (int k = 0; k < p; ++k) jrow[k] = -jrow[k];
    }
    return true;
  }

 private:
  const Nonlinearity* f_;
  const RowMatrix* X_;
  const Eigen::VectorXd* y_;
  Eigen::Index begin_;
};

/// Free-run residuals y(t) - yhat(t) of a group of outputs over one window.
class SimulationCost final : public ceres::CostFunction {
 public:
  SimulationCost(ShootingWindow w, const RegressorLayout* layout, const OutputLimits* limits,
                 const std::vector<int>* group, std::vector<const Nonlinearity*> maps)
      : w_(w), layout_(layout), limits_(limits), group_(group), maps_(std::move(maps)) {
    const int lag = layout_->max_lag();
    set_num_residuals(static_cast<int>(w_.end - w_.begin - lag) * static_cast<int>(group_->size()));
    for (const auto* m : maps_) {
      offsets_.push_back(total_params_);
      mutable_parameter_block_sizes()->push_back(m->num_parameters());
      total_params_ += m->num_parameters();
    }
    slot_.assign(static_cast<std::size_t>(layout_->ny()), -1);
    for (std::size_t g = 0; g < group_->size(); ++g)
      slot_[static_cast<std::size_t>((*group_)[g])] = static_cast<int>(g);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int ng = static_cast<int>(group_->size());
    const int lag = layout_->max_lag();
    const bool jac = jacobians != nullptr;
    const Eigen::Index P = total_params_;
    const Experiment& e = *w_.e;
    const Eigen::Index n = w_.end - w_.begin;
    std::vector<double> x, dtheta, dx;
    // Sensitivities of the last lag+1 samples: ring[(t % (lag+1))][g][P].
    std::vector<double> ring(jac ? static_cast<std::size_t>((lag + 1) * ng * P) : 0, 0.0);
    auto S = [&](Eigen::Index t, int g) { return ring.data() + ((t % (lag + 1)) * ng + g) * P; };
    // Window-local outputs: rows 0..lag-1 measured, then simulated.
    Eigen::MatrixXd yhat = e.y.middleRows(w_.begin, n);
    int res = 0;
    for (Eigen::Index t = lag; t < n; ++t) {
      const Eigen::Index tg = w_.begin + t;  // sample in the experiment
      for (int g = 0; g < ng; ++g) {
        const int i = (*group_)[static_cast<std::size_t>(g)];
        const auto& terms = layout_->terms(i);
        const Nonlinearity* f = maps_[static_cast<std::size_t>(g)];
        x.resize(terms.size());
        dx.resize(terms.size());
        dtheta.resize(static_cast<std::size_t>(f->num_parameters()));
        for (std::size_t c = 0; c < terms.size(); ++c) {
          const auto& term = terms[c];
          x[c] =
              term.is_output ? yhat(t - term.lag, term.channel) : e.u(tg - term.lag, term.channel);
        }
        const double raw = f->Evaluate(parameters[g], x.data(), jac ? dtheta.data() : nullptr,
                                       jac ? dx.data() : nullptr);
        if (!std::isfinite(raw)) return false;
        // A saturated sample does not move with theta: its sensitivity is 0.
        const double v = limits_->Apply(i, raw);
        const bool saturated = v != raw;
        yhat(t, i) = v;
        residuals[res] = e.y(tg, i) - v;
        if (jac) {
          double* s = S(t, g);
          std::fill(s, s + P, 0.0);
          if (saturated) {
            for (int b = 0; b < ng; ++b)
              if (jacobians[b])
                std::fill_n(jacobians[b] + static_cast<std::ptrdiff_t>(res) *
                                               maps_[static_cast<std::size_t>(b)]->num_parameters(),
                            maps_[static_cast<std::size_t>(b)]->num_parameters(), 0.0);
            ++res;
            continue;
          }
          std::copy(dtheta.begin(), dtheta.end(), s + offsets_[static_cast<std::size_t>(g)]);
          for (std::size_t c = 0; c < terms.size(); ++c) {
            const auto& term = terms[c];
            if (!term.is_output || t - term.lag < lag || dx[c] == 0.0) continue;
            const double* sp = S(t - term.lag, slot_[static_cast<std::size_t>(term.channel)]);
            for (Eigen::Index k = 0; k < P; ++k) s[k] += dx[c] * sp[k];
          }
          for (int b = 0; b < ng; ++b) {
            if (!jacobians[b]) continue;
            const int pb = maps_[static_cast<std::size_t>(b)]->num_parameters();
            double* row = jacobians[b] + static_cast<std::ptrdiff_t>(res) * pb;
            const double* src = s + offsets_[static_cast<std::size_t>(b)];
            for (int k = 0; k < pb; ++k) {
              row[k] = -src[k];
              if (!std::isfinite(row[k])) return false;
            }
          }
        }
        ++res;
      }
    }
    return true;
  }

 private:
  ShootingWindow w_;
  const RegressorLayout* layout_;
  const OutputLimits* limits_;
  const std::vector<int>* group_;
  std::vector<const Nonlinearity*> maps_;
  std::vector<int> offsets_;
  std::vector<int> slot_;
  int total_params_ = 0;
};

/// The residuals of PredictionCost for the normal-equation solver.
class PredictionResiduals final : public DenseResiduals {
 public:
  PredictionResiduals(const Nonlinearity* f, const RowMatrix* X, const Eigen::VectorXd* y)
      : f_(f), X_(X), y_(y) {}
  Eigen::Index rows() const override { return X_->rows(); }
  int parameters() const override { return f_->num_parameters(); }
  bool Evaluate(const double* theta, Eigen::Index begin, Eigen::Index end, double* r,
                PanelMatrix* jacobian, Eigen::Index first_row) const override {
    constexpr int kRows = 32;  // rows per EvaluateRows call
    const int p = f_->num_parameters();
    std::vector<double> v(kRows), d(jacobian ? static_cast<std::size_t>(kRows * p) : 0);
    for (Eigen::Index row0 = begin; row0 < end; row0 += kRows) {
      const int m = static_cast<int>(std::min<Eigen::Index>(kRows, end - row0));
      f_->EvaluateRows(theta, X_->row(row0).data(), X_->cols(), m, v.data(),
                       jacobian ? d.data() : nullptr);
      for (int t = 0; t < m; ++t) {
        const double res = (*y_)(row0 + t) - v[static_cast<std::size_t>(t)];
        r[row0 + t - begin] = res;
        if (!std::isfinite(res)) return false;
      }
      if (!jacobian) continue;
      if (!Eigen::Map<const Eigen::VectorXd>(d.data(), static_cast<Eigen::Index>(m) * p)
               .allFinite())
        return false;
      // dr/dtheta = -dF/dtheta.
      jacobian->SetRows(first_row + row0 - begin, m, p, d.data(), p, -1.0);
    }
    return true;
  }

 private:
  const Nonlinearity* f_;
  const RowMatrix* X_;
  const Eigen::VectorXd* y_;
};

}  // namespace

RefineResult RefinePrediction(Nonlinearity& f, const RegressionData& data, int output,
                              const RefineOptions& options,
                              std::vector<Eigen::VectorXd>* iterates) {
  const RowMatrix Xr = data.X;
  Eigen::VectorXd theta = f.parameters();
  if (iterates) iterates->assign(1, theta);
  LmMonitor monitor("lm-pred", output, options, [&](const ceres::IterationSummary& s) {
    if (iterates && s.iteration > 0 && s.step_is_successful && theta.allFinite())
      iterates->push_back(theta);
    return true;
  });
  RefineResult r;
  if (f.num_parameters() > kNormalEquationsAbove) {
    const PredictionResiduals residuals(&f, &Xr, &data.y);
    r = RunNormalLm(residuals, theta, options.max_iterations, options.normal_threads, &monitor);
  } else {
    ceres::Problem problem;
    constexpr int kBlock = 128;
    for (Eigen::Index b = 0; b < data.X.rows(); b += kBlock) {
      const int count = static_cast<int>(std::min<Eigen::Index>(kBlock, data.X.rows() - b));
      problem.AddResidualBlock(new PredictionCost(&f, &Xr, &data.y, b, count), nullptr,
                               theta.data());
    }
    r = RunLm(problem, options.max_iterations, options.threads, &monitor);
  }
  if (r.final_cost <= r.initial_cost && theta.allFinite()) f.set_parameters(theta);
  return r;
}

std::vector<int> DefaultWindowSchedule(const Dataset& train, int max_lag) {
  Eigen::Index longest = 0;
  for (const auto& e : train.experiments()) longest = std::max(longest, e.samples());
  std::vector<int> w;
  // A window must span the plant's response for its free run to say
  // anything the one-step error does not: the first is 256 samples (or
  // 4 max_lag); shorter ones mislead the search on slow plants (Cascaded
  // Tanks, settling over about 100 samples: 0.40 V from a 16-sample first
  // window, 0.30 V from 256).
  for (Eigen::Index len = std::max(256, 4 * max_lag); len < longest / 2; len *= 4)
    w.push_back(static_cast<int>(len));
  w.push_back(0);
  return w;
}

double FreeRunError(const NarxModel& model, const Dataset& data, const std::vector<int>& outputs,
                    const OutputEnvelope& envelope) {
  const Eigen::Index lag = model.layout().max_lag();
  double err = 0.0;
  for (const auto& e : data.experiments()) {
    if (e.samples() <= lag) continue;
    bool diverged = false;
    const Eigen::MatrixXd yhat = model.Simulate(e.u, e.y.topRows(lag), &envelope, &diverged);
    if (diverged) return std::numeric_limits<double>::infinity();
    for (int i : outputs)
      err +=
          (e.y.col(i).tail(e.samples() - lag) - yhat.col(i).tail(e.samples() - lag)).squaredNorm();
  }
  return std::isfinite(err) ? err : std::numeric_limits<double>::infinity();
}

RefineResult RefineSimulation(NarxModel& model, const Dataset& train, const std::vector<int>& group,
                              const SimulationRefineOptions& options) {
  const int lag = model.layout().max_lag();
  const Dataset& score_data = options.holdout ? *options.holdout : train;
  std::vector<Eigen::VectorXd> thetas;
  for (int i : group) thetas.push_back(model.map(i).parameters());
  // Scoring runs on a private copy: other groups may be refined concurrently
  // on `model`, and this group's outputs do not depend on theirs.
  NarxModel scratch = model;
  auto score = [&]() {
    for (std::size_t g = 0; g < group.size(); ++g)
      scratch.mutable_map(group[g]).set_parameters(thetas[g]);
    // Bounded on the training data too: a candidate that diverges there is not one.
    if (options.holdout && !std::isfinite(FreeRunError(scratch, train, group, options.envelope)))
      return std::numeric_limits<double>::infinity();
    return FreeRunError(scratch, score_data, group, options.envelope);
  };
  std::vector<Eigen::VectorXd> best = thetas;
  double best_score = score();
  RefineResult total;
  total.initial_cost = best_score;
  const std::vector<int> schedule =
      options.windows.empty() ? DefaultWindowSchedule(train, lag) : options.windows;
  int since_best = 0, accepted = 0;
  for (std::size_t stage = 0; stage < schedule.size(); ++stage) {
    if (Interrupted(options.lm.interrupt)) break;
    thetas = best;  // each stage starts from the best iterate so far
    std::vector<const Nonlinearity*> maps;
    for (int i : group) maps.push_back(&model.map(i));
    ceres::Problem problem;
    std::vector<double*> blocks;
    for (auto& t : thetas) blocks.push_back(t.data());
    const std::vector<ShootingWindow> windows = ShootingWindows(train, lag, schedule[stage]);
    if (windows.empty()) break;
    for (const auto& w : windows)
      problem.AddResidualBlock(
          new SimulationCost(w, &model.layout(), &model.limits(), &group, maps), nullptr, blocks);
    since_best = 0;
    LmMonitor monitor("lm-sim", group.front(), options.lm, [&](const ceres::IterationSummary& s) {
      if (s.iteration == 0 || !s.step_is_successful) return true;
      ++accepted;
      const double sc = score();
      if (sc < best_score) {
        best_score = sc;
        best = thetas;
        since_best = 0;
        total.best_iteration = accepted;
      } else if (++since_best >= options.patience) {
        return false;
      }
      return true;
    });
    const RefineResult r = RunLm(problem, options.lm.max_iterations, options.lm.threads, &monitor);
    total.iterations += std::max(0, r.iterations);
    total.termination =
        (schedule[stage] > 0 ? fmt::format("windows of {} samples: ", schedule[stage])
                             : std::string("whole experiments: ")) +
        (monitor.stopped ? fmt::format("stopped early, no better hold-out free run in {} "
                                       "iterations",
                                       options.patience)
                         : r.termination);
    total.interrupted = total.interrupted || r.interrupted;
  }
  for (std::size_t g = 0; g < group.size(); ++g)
    model.mutable_map(group[g]).set_parameters(best[g]);
  total.final_cost = best_score;
  return total;
}

}  // namespace ugv
