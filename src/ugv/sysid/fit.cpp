#include "ugv/sysid/fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <glog/logging.h>

#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <thread>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/metrics.h"
#include "ugv/sysid/sigmoidnet.h"
#include "ugv/sysid/wavenet.h"

namespace ugv {

NonlinearityType ParseNonlinearityType(const std::string& text) {
  if (text == "wavenet") return NonlinearityType::kWavenet;
  if (text == "sigmoidnet") return NonlinearityType::kSigmoidnet;
  if (text == "linear") return NonlinearityType::kLinear;
  throw InputError(
      fmt::format("--nonlinearity: '{}' is not one of wavenet, sigmoidnet, linear", text));
}

Focus ParseFocus(const std::string& text) {
  if (text == "prediction") return Focus::kPrediction;
  if (text == "simulation") return Focus::kSimulation;
  throw InputError(fmt::format("--focus: '{}' is not one of prediction, simulation", text));
}

std::string ToString(NonlinearityType t) {
  switch (t) {
    case NonlinearityType::kWavenet:
      return "wavenet";
    case NonlinearityType::kSigmoidnet:
      return "sigmoidnet";
    case NonlinearityType::kLinear:
      return "linear";
  }
  return "?";
}

std::string ToString(Focus f) { return f == Focus::kPrediction ? "prediction" : "simulation"; }

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const std::string& OutputName(const Dataset& d, int i) {
  return d.outputs()[static_cast<std::size_t>(i)].name;
}

void CheckSamples(const Dataset& d, int output, Eigen::Index rows, Eigen::Index params) {
  if (rows < std::max<Eigen::Index>(params, 2))
    throw InputError(fmt::format(
        "too few samples: output '{}' has {} usable samples (after the initial lags of each "
        "experiment) for {} parameters",
        OutputName(d, output), rows, params));
}

/// Least squares min |A x - b| by column-pivoting QR; throws if A is rank deficient.
Eigen::VectorXd SolveLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                  const std::string& what) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  qr.setThreshold(1e-11);
  if (qr.rank() < A.cols())
    throw InputError(
        fmt::format("singular problem: {}: the {} regressors are linearly dependent on this data "
                    "(rank {}); use other orders or more exciting data",
                    what, A.cols(), qr.rank()));
  return qr.solve(b);
}

// ---------------------------------------------------------------------------
// Candidate units.

struct CandidateUnit {
  bool scaling = false;  ///< wavenet: scaling function instead of wavelet
  double scalar = 0.0;   ///< wavenet: dilation b;  sigmoidnet: translation c
  Eigen::VectorXd vec;   ///< wavenet: translation c; sigmoidnet: dilation vector b
};

double UnitValue(NonlinearityType type, const CandidateUnit& c, const double* xq, int q) {
  if (type == NonlinearityType::kWavenet) {
    double s = 0.0;
    for (int i = 0; i < q; ++i) {
      const double v = xq[i] - c.vec[i];
      s += v * v;
    }
    const double rho = c.scalar * c.scalar * s;
    const double e = std::exp(-0.5 * rho);
    return c.scaling ? e : (q - rho) * e;
  }
  double z = -c.scalar;
  for (int i = 0; i < q; ++i) z += xq[i] * c.vec[i];
  return z >= 0.0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z));
}

Eigen::VectorXd UnitColumn(NonlinearityType type, const CandidateUnit& c, const RowMatrix& XQ) {
  Eigen::VectorXd col(XQ.rows());
  const int q = static_cast<int>(XQ.cols());
  for (Eigen::Index r = 0; r < XQ.rows(); ++r) col(r) = UnitValue(type, c, XQ.row(r).data(), q);
  return col;
}

/// Dyadic lattice (Zhang 1997): at level j the projected data box is cut into
/// 2^j cells per axis; every lattice node that is the nearest node of at least
/// `min_count` data points becomes a candidate centre, with dilation
/// sqrt(q) 2^j / w so the wavelet's main lobe spans about one cell.
/// Scaling functions are added at the two coarsest levels, as in idWaveletNetwork.
std::vector<CandidateUnit> WaveletCandidates(const RowMatrix& XQ, int max_candidates) {
  const int q = static_cast<int>(XQ.cols());
  const Eigen::RowVectorXd lo = XQ.colwise().minCoeff(), hi = XQ.colwise().maxCoeff();
  const Eigen::RowVectorXd width = (hi - lo).cwiseMax(1e-12);
  const double w_mean = width.mean();
  const int min_count = std::max(3, static_cast<int>(XQ.rows() / 4000));
  const int per_level = std::max(50, max_candidates / 4);
  std::vector<CandidateUnit> out;
  for (int level = 0; level <= 8 && static_cast<int>(out.size()) < max_candidates; ++level) {
    const double cells = std::ldexp(1.0, level);
    std::map<std::vector<int>, int> count;
    std::vector<int> key(static_cast<std::size_t>(q));
    for (Eigen::Index r = 0; r < XQ.rows(); ++r) {
      for (int i = 0; i < q; ++i)
        key[static_cast<std::size_t>(i)] =
            static_cast<int>(std::lround((XQ(r, i) - lo(i)) / width(i) * cells));
      ++count[key];
    }
    std::vector<std::pair<int, std::vector<int>>> nodes;
    for (const auto& [k, n] : count)
      if (n >= min_count) nodes.emplace_back(n, k);
    // Most populated first; ties by node index, so the order is deterministic.
    std::stable_sort(nodes.begin(), nodes.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    const double dilation = std::sqrt(static_cast<double>(q)) * cells / w_mean;
    int added = 0;
    for (const auto& node : nodes) {
      if (added >= per_level || static_cast<int>(out.size()) >= max_candidates) break;
      Eigen::VectorXd c(q);
      for (int i = 0; i < q; ++i)
        c(i) = lo(i) + width(i) * node.second[static_cast<std::size_t>(i)] / cells;
      out.push_back({false, dilation, c});
      ++added;
      if (level <= 1 && static_cast<int>(out.size()) < max_candidates) {
        out.push_back({true, dilation / 2.0, c});
        ++added;
      }
    }
  }
  return out;
}

/// Ridge units through random data points with random directions and slopes.
std::vector<CandidateUnit> SigmoidCandidates(const RowMatrix& XQ, int max_candidates, Rng& rng) {
  const int q = static_cast<int>(XQ.cols());
  const double slopes[] = {0.5, 1.0, 2.0, 4.0};
  std::vector<CandidateUnit> out;
  for (int m = 0; m < max_candidates; ++m) {
    Eigen::VectorXd b(q);
    for (int i = 0; i < q; ++i) b(i) = rng.Normal();
    b *= slopes[m % 4] / std::max(b.norm(), 1e-12);
    const int row = rng.UniformInt(0, static_cast<int>(XQ.rows()) - 1);
    const double c = XQ.row(row).dot(b.transpose());
    out.push_back({false, c, b});
  }
  return out;
}

// ---------------------------------------------------------------------------
// Orthogonal forward selection.

/// Greedy selection of up to `k` columns of `cand` (modified in place) that
/// most reduce the residual of y after the `base` columns. `on_step` is called
/// after each selection with the selected indices; returning false stops.
std::vector<int> ForwardSelect(
    const Eigen::MatrixXd& base, Eigen::MatrixXd& cand, const Eigen::VectorXd& y, int k,
    const std::function<bool(const std::vector<int>&, double)>& on_step) {
  const Eigen::Index n = y.size();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(base);
  const Eigen::MatrixXd Qb = qr.householderQ() * Eigen::MatrixXd::Identity(n, base.cols());
  Eigen::VectorXd r = y - Qb * (Qb.transpose() * y);
  cand -= Qb * (Qb.transpose() * cand);
  Eigen::VectorXd norm2 = cand.colwise().squaredNorm().transpose();
  const Eigen::VectorXd norm2_start = norm2;
  Eigen::VectorXd g = cand.transpose() * r;
  std::vector<int> selected;
  std::vector<char> used(static_cast<std::size_t>(cand.cols()), 0);
  for (int step = 0; step < k; ++step) {
    int best = -1;
    double best_gain = 0.0;
    for (Eigen::Index m = 0; m < cand.cols(); ++m) {
      if (used[static_cast<std::size_t>(m)] || !(norm2(m) > 1e-8 * norm2_start(m)) ||
          norm2(m) <= 1e-300)
        continue;
      const double gain = g(m) * g(m) / norm2(m);
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(m);
      }
    }
    if (best < 0) break;
    used[static_cast<std::size_t>(best)] = 1;
    selected.push_back(best);
    const Eigen::VectorXd w = cand.col(best) / std::sqrt(norm2(best));
    const double wr = w.dot(r);
    r -= wr * w;
    const Eigen::RowVectorXd p = w.transpose() * cand;
    cand.noalias() -= w * p;
    g -= p.transpose() * wr;
    norm2 -= p.cwiseAbs2().transpose();
    if (on_step && !on_step(selected, r.squaredNorm())) break;
  }
  return selected;
}

// ---------------------------------------------------------------------------
// Initialisation of one output's map.

struct InitContext {
  NonlinearityType type;
  int max_candidates;
  std::uint64_t seed;
  int output;
  const std::atomic<bool>* interrupt;
  const std::function<void(const FitProgress&)>* progress;
};

bool Interrupted(const std::atomic<bool>* f) { return f && f->load(); }

Eigen::MatrixXd BaseColumns(const RowMatrix& XQ) {
  Eigen::MatrixXd B(XQ.rows(), XQ.cols() + 1);
  B.col(0).setOnes();
  B.rightCols(XQ.cols()) = XQ;
  return B;
}

std::vector<CandidateUnit> MakeCandidates(const InitContext& ctx, const RowMatrix& XQ) {
  Rng rng(ctx.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(ctx.output) + 1);
  return ctx.type == NonlinearityType::kWavenet ? WaveletCandidates(XQ, ctx.max_candidates)
                                                : SigmoidCandidates(XQ, ctx.max_candidates, rng);
}

Eigen::MatrixXd CandidateMatrix(const InitContext& ctx, const std::vector<CandidateUnit>& c,
                                const RowMatrix& XQ) {
  Eigen::MatrixXd C(XQ.rows(), static_cast<Eigen::Index>(c.size()));
  for (std::size_t m = 0; m < c.size(); ++m)
    C.col(static_cast<Eigen::Index>(m)) = UnitColumn(ctx.type, c[m], XQ);
  return C;
}

/// Coefficients [d, L, a_1..a_k] of the selected units by least squares.
Eigen::VectorXd UnitCoefficients(const InitContext& ctx, const RowMatrix& XQ,
                                 const Eigen::VectorXd& y, const std::vector<CandidateUnit>& cand,
                                 const std::vector<int>& sel, const std::string& what) {
  Eigen::MatrixXd A(XQ.rows(), XQ.cols() + 1 + static_cast<Eigen::Index>(sel.size()));
  A.leftCols(XQ.cols() + 1) = BaseColumns(XQ);
  for (std::size_t k = 0; k < sel.size(); ++k)
    A.col(XQ.cols() + 1 + static_cast<Eigen::Index>(k)) =
        UnitColumn(ctx.type, cand[static_cast<std::size_t>(sel[k])], XQ);
  return SolveLeastSquares(A, y, what);
}

std::unique_ptr<Nonlinearity> AssembleMap(const InitContext& ctx, RegressorProjection proj,
                                          const std::vector<CandidateUnit>& cand,
                                          std::vector<int> sel, const Eigen::VectorXd& coef) {
  const int q = proj.dim();
  if (ctx.type == NonlinearityType::kLinear)
    return std::make_unique<LinearMap>(std::move(proj), true, coef);
  std::vector<std::size_t> order(sel.size());
  std::iota(order.begin(), order.end(), 0);
  if (ctx.type ==
      NonlinearityType::kWavenet)  // scaling functions first, as the parameter layout wants
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return cand[static_cast<std::size_t>(sel[a])].scaling &&
             !cand[static_cast<std::size_t>(sel[b])].scaling;
    });
  Eigen::VectorXd theta(1 + q + static_cast<Eigen::Index>(sel.size()) * (2 + q));
  theta.head(1 + q) = coef.head(1 + q);
  int scaling = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const CandidateUnit& c = cand[static_cast<std::size_t>(sel[order[k]])];
    const Eigen::Index base = 1 + q + static_cast<Eigen::Index>(k) * (2 + q);
    theta[base] = coef[1 + q + static_cast<Eigen::Index>(order[k])];
    theta[base + 1] = c.scalar;
    theta.segment(base + 2, q) = c.vec;
    scaling += c.scaling ? 1 : 0;
  }
  const int n = static_cast<int>(sel.size());
  if (ctx.type == NonlinearityType::kWavenet)
    return std::make_unique<WaveletNetwork>(std::move(proj), scaling, n - scaling,
                                            std::move(theta));
  return std::make_unique<SigmoidNetwork>(std::move(proj), n, std::move(theta));
}

std::unique_ptr<Nonlinearity> InitializeMap(const InitContext& ctx, const Eigen::MatrixXd& X,
                                            const Eigen::VectorXd& y, int units,
                                            const std::string& what) {
  RegressorProjection proj = RegressorProjection::Pca(X);
  const RowMatrix XQ = proj.Apply(X);
  if (ctx.type == NonlinearityType::kLinear || units == 0) {
    const Eigen::VectorXd coef = SolveLeastSquares(BaseColumns(XQ), y, what);
    if (ctx.type == NonlinearityType::kLinear)
      return std::make_unique<LinearMap>(std::move(proj), true, coef);
    return AssembleMap(ctx, std::move(proj), {}, {}, coef);
  }
  const std::vector<CandidateUnit> cand = MakeCandidates(ctx, XQ);
  Eigen::MatrixXd C = CandidateMatrix(ctx, cand, XQ);
  const std::vector<int> sel =
      ForwardSelect(BaseColumns(XQ), C, y, units, [&](const std::vector<int>& s, double r2) {
        if (*ctx.progress)
          (*ctx.progress)({"select", ctx.output, static_cast<int>(s.size()), 0.5 * r2});
        return !Interrupted(ctx.interrupt);
      });
  C.resize(0, 0);
  const Eigen::VectorXd coef = UnitCoefficients(ctx, XQ, y, cand, sel, what);
  return AssembleMap(ctx, std::move(proj), cand, sel, coef);
}

/// Unit count with the smallest one-step RMSE on the held-out data, searched
/// on a grid of about 20 counts up to max_units.
int ChooseUnits(const InitContext& ctx, const Eigen::MatrixXd& Xfit, const Eigen::VectorXd& yfit,
                const Eigen::MatrixXd& Xhold, const Eigen::VectorXd& yhold, int max_units,
                const std::string& what) {
  const RegressorProjection proj = RegressorProjection::Pca(Xfit);
  const RowMatrix XQ = proj.Apply(Xfit), XQh = proj.Apply(Xhold);
  const std::vector<CandidateUnit> cand = MakeCandidates(ctx, XQ);
  Eigen::MatrixXd C = CandidateMatrix(ctx, cand, XQ);
  const int step = std::max(1, max_units / 20);
  int best_units = 0;
  double best_err = 0.0;
  auto score = [&](const std::vector<int>& sel) {
    Eigen::VectorXd coef;
    try {
      coef = UnitCoefficients(ctx, XQ, yfit, cand, sel, what);
    } catch (const InputError&) {
      return;  // a rank-deficient count is simply not a candidate
    }
    Eigen::VectorXd pred = BaseColumns(XQh) * coef.head(XQ.cols() + 1);
    for (std::size_t k = 0; k < sel.size(); ++k)
      pred += coef[XQ.cols() + 1 + static_cast<Eigen::Index>(k)] *
              UnitColumn(ctx.type, cand[static_cast<std::size_t>(sel[k])], XQh);
    const double err = (yhold - pred).squaredNorm();
    if (sel.empty() || err < best_err) {
      best_err = err;
      best_units = static_cast<int>(sel.size());
    }
  };
  score({});
  ForwardSelect(BaseColumns(XQ), C, yfit, max_units, [&](const std::vector<int>& s, double) {
    if (static_cast<int>(s.size()) % step == 0) score(s);
    return !Interrupted(ctx.interrupt);
  });
  return best_units;
}

// ---------------------------------------------------------------------------
// Levenberg-Marquardt refinement.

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

/// Free-run residuals y(t) - yhat(t) of a group of outputs over all experiments
/// (focus simulation). dyhat/dtheta follows the forward-sensitivity recursion
///   S_i(t) = dF_i/dtheta + sum_{terms y_j(t-l)} dF_i/dx_term S_j(t-l),
/// with S = 0 on the measured initial conditions.
class SimulationCost final : public ceres::CostFunction {
 public:
  SimulationCost(const Dataset* data, const RegressorLayout* layout, std::vector<int> group,
                 std::vector<const Nonlinearity*> maps)
      : data_(data), layout_(layout), group_(std::move(group)), maps_(std::move(maps)) {
    int rows = 0;
    for (const auto& e : data_->experiments())
      rows += static_cast<int>(std::max<Eigen::Index>(0, e.samples() - layout_->max_lag()));
    set_num_residuals(rows * static_cast<int>(group_.size()));
    total_params_ = 0;
    for (const auto* m : maps_) {
      offsets_.push_back(total_params_);
      mutable_parameter_block_sizes()->push_back(m->num_parameters());
      total_params_ += m->num_parameters();
    }
    slot_.assign(static_cast<std::size_t>(layout_->ny()), -1);
    for (std::size_t g = 0; g < group_.size(); ++g)
      slot_[static_cast<std::size_t>(group_[g])] = static_cast<int>(g);
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int ng = static_cast<int>(group_.size());
    const int lag = layout_->max_lag();
    const bool jac = jacobians != nullptr;
    const Eigen::Index P = total_params_;
    std::vector<double> x, dtheta, dx;
    // Sensitivities of the last lag+1 samples: ring[(t % (lag+1))][g][P].
    std::vector<double> ring(jac ? static_cast<std::size_t>((lag + 1) * ng * P) : 0);
    auto S = [&](Eigen::Index t, int g) { return ring.data() + ((t % (lag + 1)) * ng + g) * P; };
    int res = 0;
    for (const auto& e : data_->experiments()) {
      if (e.samples() <= lag) continue;
      Eigen::MatrixXd yhat = e.y;  // first `lag` rows: measured initial conditions
      if (jac) std::fill(ring.begin(), ring.end(), 0.0);
      for (Eigen::Index t = lag; t < e.samples(); ++t) {
        for (int g = 0; g < ng; ++g) {
          const int i = group_[static_cast<std::size_t>(g)];
          const auto& terms = layout_->terms(i);
          const Nonlinearity* f = maps_[static_cast<std::size_t>(g)];
          x.resize(terms.size());
          dx.resize(terms.size());
          dtheta.resize(static_cast<std::size_t>(f->num_parameters()));
          for (std::size_t c = 0; c < terms.size(); ++c) {
            const auto& term = terms[c];
            x[c] =
                term.is_output ? yhat(t - term.lag, term.channel) : e.u(t - term.lag, term.channel);
          }
          const double v = f->Evaluate(parameters[g], x.data(), jac ? dtheta.data() : nullptr,
                                       jac ? dx.data() : nullptr);
          if (!std::isfinite(v)) return false;
          yhat(t, i) = v;
          residuals[res] = e.y(t, i) - v;
          if (jac) {
            double* s = S(t, g);
            std::fill(s, s + P, 0.0);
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
    }
    return true;
  }

 private:
  const Dataset* data_;
  const RegressorLayout* layout_;
  std::vector<int> group_;
  std::vector<const Nonlinearity*> maps_;
  std::vector<int> offsets_;
  std::vector<int> slot_;
  int total_params_ = 0;
};

class Monitor final : public ceres::IterationCallback {
 public:
  Monitor(std::string stage, int output, const NarxFitOptions& o)
      : stage_(std::move(stage)), output_(output), options_(o) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (options_.progress) options_.progress({stage_, output_, s.iteration, s.cost});
    if (Interrupted(options_.interrupt)) {
      interrupted = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool interrupted = false;

 private:
  std::string stage_;
  int output_;
  const NarxFitOptions& options_;
};

struct RefineResult {
  std::string termination;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool interrupted = false;
};

/// Solves `problem` whose parameter blocks are `thetas`; writes them back only
/// if the cost did not grow (LM only accepts decreasing steps; this guards
/// against a failed first evaluation).
RefineResult RunLm(ceres::Problem& problem, const std::string& stage, int output,
                   const NarxFitOptions& options) {
  // Ceres reports rejected steps (e.g. a failed Cholesky on an ill-conditioned
  // trial step) through glog on stderr; the outcome is in the summary already.
  static std::once_flag quiet;
  std::call_once(quiet, [] { FLAGS_minloglevel = google::GLOG_FATAL; });
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // Normal equations are much cheaper for the tall Jacobians of large
  // networks; small problems afford the better-conditioned QR.
  so.linear_solver_type =
      problem.NumParameters() > 200 ? ceres::DENSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-7;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-9;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  Monitor monitor(stage, output, options);
  so.callbacks.push_back(&monitor);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  RefineResult r;
  r.termination = monitor.interrupted ? "interrupted" : summary.message;
  r.iterations = static_cast<int>(summary.iterations.size()) - 1;
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.interrupted = monitor.interrupted;
  return r;
}

RefineResult RefinePrediction(Nonlinearity& f, const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                              int output, const NarxFitOptions& options) {
  const RowMatrix Xr = X;
  Eigen::VectorXd theta = f.parameters();
  ceres::Problem problem;
  constexpr int kBlock = 128;
  for (Eigen::Index b = 0; b < X.rows(); b += kBlock) {
    const int count = static_cast<int>(std::min<Eigen::Index>(kBlock, X.rows() - b));
    problem.AddResidualBlock(new PredictionCost(&f, &Xr, &y, b, count), nullptr, theta.data());
  }
  RefineResult r = RunLm(problem, "lm-pred", output, options);
  if (r.final_cost <= r.initial_cost && theta.allFinite()) f.set_parameters(theta);
  return r;
}

RefineResult RefineSimulation(NarxModel& model, const Dataset& data, const std::vector<int>& group,
                              const NarxFitOptions& options) {
  std::vector<Eigen::VectorXd> thetas;
  std::vector<const Nonlinearity*> maps;
  for (int i : group) {
    thetas.push_back(model.map(i).parameters());
    maps.push_back(&model.map(i));
  }
  ceres::Problem problem;
  std::vector<double*> blocks;
  for (auto& t : thetas) blocks.push_back(t.data());
  problem.AddResidualBlock(new SimulationCost(&data, &model.layout(), group, maps), nullptr,
                           blocks);
  RefineResult r = RunLm(problem, "lm-sim", group.front(), options);
  bool finite = true;
  for (const auto& t : thetas) finite = finite && t.allFinite();
  if (r.final_cost <= r.initial_cost && finite)
    for (std::size_t g = 0; g < group.size(); ++g)
      model.mutable_map(group[g]).set_parameters(thetas[g]);
  return r;
}

/// Runs fn(0 .. n-1) on up to `threads` threads; rethrows the first exception.
void RunParallel(int n, int threads, const std::function<void(int)>& fn) {
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex m;
  auto worker = [&]() {
    for (int k = next++; k < n; k = next++) {
      try {
        fn(k);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, n); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// Outputs that feed each other's regressors (connected through na), which a
/// simulation-focus refinement must treat together.
std::vector<std::vector<int>> FeedbackGroups(const NarxOrders& o) {
  const int ny = o.ny();
  std::vector<int> parent(static_cast<std::size_t>(ny));
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int a) {
    return parent[static_cast<std::size_t>(a)] == a
               ? a
               : parent[static_cast<std::size_t>(a)] = find(parent[static_cast<std::size_t>(a)]);
  };
  for (int i = 0; i < ny; ++i)
    for (int j = 0; j < ny; ++j)
      if (o.na(i, j) > 0) parent[static_cast<std::size_t>(find(i))] = find(j);
  std::map<int, std::vector<int>> groups;
  for (int i = 0; i < ny; ++i) groups[find(i)].push_back(i);
  std::vector<std::vector<int>> out;
  for (auto& [root, g] : groups) out.push_back(g);
  return out;
}

/// Sum of squared free-run errors over all outputs and experiments (inf if it diverges).
double SimulationError(const NarxModel& m, const Dataset& d) {
  double e = 0.0;
  const Eigen::Index lag = m.layout().max_lag();
  for (const auto& x : d.experiments()) {
    if (x.samples() <= lag) continue;
    e += (x.y - m.Simulate(x.u, x.y.topRows(lag))).squaredNorm();
  }
  return std::isfinite(e) ? e : std::numeric_limits<double>::infinity();
}

}  // namespace

NarxModel FitArx(const Dataset& est, const NarxOrders& orders) {
  ValidateOrders(orders, est.ny(), est.nu());
  const RegressorLayout layout(orders);
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  for (int i = 0; i < est.ny(); ++i) {
    const RegressionData d = BuildRegressors(est, layout, i);
    CheckSamples(est, i, d.X.rows(), d.X.cols());
    const Eigen::VectorXd theta =
        SolveLeastSquares(d.X, d.y, fmt::format("ARX output '{}'", OutputName(est, i)));
    maps.push_back(
        std::make_unique<LinearMap>(RegressorProjection::Identity(layout.dim(i)), false, theta));
  }
  return NarxModel(ModelStructure::kArx, est.sample_time_s(), est.inputs(), est.outputs(), orders,
                   std::move(maps));
}

NarxModel FitNarx(const Dataset& est, const NarxOrders& orders, const NarxFitOptions& options,
                  FitSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  ValidateOrders(orders, est.ny(), est.nu());
  const int ny = est.ny();
  std::vector<int> units(static_cast<std::size_t>(ny), -1);
  if (options.nonlinearity == NonlinearityType::kLinear) {
    std::fill(units.begin(), units.end(), 0);
  } else if (options.units.size() == 1) {
    std::fill(units.begin(), units.end(), options.units[0]);
  } else if (options.units.size() == static_cast<std::size_t>(ny)) {
    units = options.units;
  } else if (!options.units.empty()) {
    throw InputError(fmt::format("--units: give one count or one per output ({}), got {}", ny,
                                 options.units.size()));
  }
  for (int u : units)
    if (u < -1 || u > 2000) throw InputError(fmt::format("--units: {} is outside 0 .. 2000", u));
  if (options.max_iterations < 0) throw InputError("maximum iterations must be >= 0");

  if (options.focus == Focus::kSimulation && options.max_iterations > 0 &&
      std::find(units.begin(), units.end(), -1) != units.end()) {
    // Free-run behaviour is what this focus is for, and one-step scores
    // predict it poorly: choose one count for all outputs by fitting with
    // the full options on the head of each estimation experiment and
    // simulating its held-out tail.
    const auto [fit, hold] = est.SplitByFraction(1.0 - options.holdout_fraction);
    double best_score = -std::numeric_limits<double>::infinity();
    int best_units = 0;
    for (int k : {0, 1, 2, 3, 5, 8, 12, 20, 30, 45, 60, 90, 120}) {
      if (k > options.max_units || Interrupted(options.interrupt)) break;
      NarxFitOptions trial = options;
      trial.units = {k};
      trial.progress = nullptr;
      double score = -std::numeric_limits<double>::infinity();
      try {
        const DatasetMetrics m = EvaluateModel(FitNarx(fit, orders, trial), hold);
        score = 0.0;
        for (const auto& o : m.outputs) score += o.fit_simulation_pct / ny;
      } catch (const InputError&) {
        break;  // too few samples for this many units: larger counts fail too
      }
      if (std::isfinite(score) && score > best_score) {
        best_score = score;
        best_units = k;
      }
    }
    for (auto& u : units)
      if (u < 0) u = best_units;
  }

  const RegressorLayout layout(orders);
  std::vector<RegressionData> data(static_cast<std::size_t>(ny));
  for (int i = 0; i < ny; ++i) {
    data[static_cast<std::size_t>(i)] = BuildRegressors(est, layout, i);
    const Eigen::Index p =
        1 + layout.dim(i) + std::max(units[static_cast<std::size_t>(i)], 0) * (2 + layout.dim(i));
    CheckSamples(est, i, data[static_cast<std::size_t>(i)].X.rows(), p);
  }
  std::vector<std::unique_ptr<Nonlinearity>> maps(static_cast<std::size_t>(ny));
  std::vector<std::unique_ptr<Nonlinearity>> initial(static_cast<std::size_t>(ny));
  std::vector<RefineResult> refine(static_cast<std::size_t>(ny));
  const bool refine_prediction = options.max_iterations > 0;
  RunParallel(ny, options.threads, [&](int i) {
    const auto ui = static_cast<std::size_t>(i);
    const InitContext ctx{options.nonlinearity, options.max_candidates, options.seed, i,
                          options.interrupt,    &options.progress};
    const std::string what = fmt::format("NARX output '{}'", OutputName(est, i));
    if (units[ui] < 0) {
      const auto [fit, hold] = est.SplitByFraction(1.0 - options.holdout_fraction);
      const RegressionData a = BuildRegressors(fit, layout, i),
                           b = BuildRegressors(hold, layout, i);
      if (a.X.rows() < 2 || b.X.rows() < 1)
        throw InputError(fmt::format("too few samples to choose the unit count of output '{}'",
                                     OutputName(est, i)));
      units[ui] = ChooseUnits(ctx, a.X, a.y, b.X, b.y, options.max_units, what);
    }
    maps[ui] = InitializeMap(ctx, data[ui].X, data[ui].y, units[ui], what);
    initial[ui] = maps[ui]->Clone();
    if (refine_prediction && !Interrupted(options.interrupt))
      refine[ui] = RefinePrediction(*maps[ui], data[ui].X, data[ui].y, i, options);
  });
  NarxModel model(ModelStructure::kNarx, est.sample_time_s(), est.inputs(), est.outputs(), orders,
                  std::move(maps));
  if (options.focus == Focus::kSimulation && refine_prediction) {
    // The one-step optimum can be a poor (even unstable) start for the
    // free-run search: start from whichever of it and the initialisation
    // simulates the estimation data better.
    NarxModel init_model(ModelStructure::kNarx, est.sample_time_s(), est.inputs(), est.outputs(),
                         orders, std::move(initial));
    if (SimulationError(init_model, est) < SimulationError(model, est))
      model = std::move(init_model);
  }

  FitSummary s;
  for (int i = 0; i < ny; ++i) {
    // The units actually selected: fewer than asked when forward selection
    // was interrupted or ran out of independent candidates.
    const int q = model.map(i).projection().dim();
    s.units.push_back((model.map(i).num_parameters() - 1 - q) / (2 + q));
  }
  if (refine_prediction)
    for (const auto& r : refine) {
      s.termination.push_back(r.termination.empty() ? "interrupted before refinement"
                                                    : r.termination);
      s.iterations.push_back(r.iterations);
      s.initial_cost.push_back(r.initial_cost);
      s.final_cost.push_back(r.final_cost);
    }
  if (options.focus == Focus::kSimulation && options.max_iterations > 0 &&
      !Interrupted(options.interrupt)) {
    const auto groups = FeedbackGroups(orders);
    std::vector<RefineResult> results(groups.size());
    RunParallel(static_cast<int>(groups.size()), options.threads, [&](int g) {
      results[static_cast<std::size_t>(g)] =
          RefineSimulation(model, est, groups[static_cast<std::size_t>(g)], options);
    });
    for (const auto& r : results) {
      s.termination.push_back(r.termination);
      s.iterations.push_back(r.iterations);
      s.initial_cost.push_back(r.initial_cost);
      s.final_cost.push_back(r.final_cost);
    }
  }
  s.interrupted = Interrupted(options.interrupt);
  s.fit_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return model;
}

}  // namespace ugv
