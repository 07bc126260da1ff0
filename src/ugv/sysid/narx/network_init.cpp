#include "ugv/sysid/narx/network_init.h"

#include <fmt/format.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "ugv/core/error.h"
#include "ugv/core/parallel.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/narx/forward_selection.h"
#include "ugv/sysid/narx/regressors.h"

namespace ugv {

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

namespace {

using RowMatrix = ProjectedRegressors;

Eigen::VectorXd UnitColumn(const NetworkUnits& units, const CandidateUnit& c, const RowMatrix& XQ) {
  Eigen::VectorXd col(XQ.rows());
  const int q = static_cast<int>(XQ.cols());
  for (Eigen::Index r = 0; r < XQ.rows(); ++r) col(r) = units.Value(c, XQ.row(r).data(), q);
  return col;
}

bool Interrupted(const std::atomic<bool>* f) { return f && f->load(); }

Eigen::MatrixXd BaseColumns(const RowMatrix& XQ) {
  Eigen::MatrixXd B(XQ.rows(), XQ.cols() + 1);
  B.col(0).setOnes();
  B.rightCols(XQ.cols()) = XQ;
  return B;
}

std::vector<CandidateUnit> MakeCandidates(const NetworkInit& ctx, const RowMatrix& XQ) {
  Rng rng(ctx.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(ctx.output) + 1);
  return ctx.units->Candidates(XQ, ctx.max_candidates, rng);
}

Eigen::MatrixXd CandidateMatrix(const NetworkInit& ctx, const std::vector<CandidateUnit>& c,
                                const RowMatrix& XQ) {
  Eigen::MatrixXd C(XQ.rows(), static_cast<Eigen::Index>(c.size()));
  const int q = static_cast<int>(XQ.cols());
  RunParallel(static_cast<int>(c.size()), ctx.threads, [&](int m) {
    double* col = C.col(m).data();
    for (Eigen::Index r = 0; r < XQ.rows(); ++r)
      col[r] = ctx.units->Value(c[static_cast<std::size_t>(m)], XQ.row(r).data(), q);
  });
  return C;
}

/// Coefficients [d, L, a_1..a_k] of the selected units by least squares.
Eigen::VectorXd UnitCoefficients(const NetworkInit& ctx, const RowMatrix& XQ,
                                 const Eigen::VectorXd& y, const std::vector<CandidateUnit>& cand,
                                 const std::vector<int>& sel, const std::string& what) {
  Eigen::MatrixXd A(XQ.rows(), XQ.cols() + 1 + static_cast<Eigen::Index>(sel.size()));
  A.leftCols(XQ.cols() + 1) = BaseColumns(XQ);
  for (std::size_t k = 0; k < sel.size(); ++k)
    A.col(XQ.cols() + 1 + static_cast<Eigen::Index>(k)) =
        UnitColumn(*ctx.units, cand[static_cast<std::size_t>(sel[k])], XQ);
  return SolveLeastSquares(A, y, what);
}

std::unique_ptr<Nonlinearity> AssembleMap(const NetworkInit& ctx, RegressorProjection proj,
                                          const std::vector<CandidateUnit>& cand,
                                          std::vector<int> sel, const Eigen::VectorXd& coef) {
  const int q = proj.dim();
  if (ctx.units == nullptr) return std::make_unique<LinearMap>(std::move(proj), true, coef);
  // The units of the first group (scaling functions) first, as the parameter layout wants.
  std::vector<std::size_t> order(sel.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return cand[static_cast<std::size_t>(sel[a])].scaling &&
           !cand[static_cast<std::size_t>(sel[b])].scaling;
  });
  Eigen::VectorXd theta(1 + q + static_cast<Eigen::Index>(sel.size()) * (2 + q));
  theta.head(1 + q) = coef.head(1 + q);
  int first_group = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const CandidateUnit& c = cand[static_cast<std::size_t>(sel[order[k]])];
    const Eigen::Index base = 1 + q + static_cast<Eigen::Index>(k) * (2 + q);
    theta[base] = coef[1 + q + static_cast<Eigen::Index>(order[k])];
    theta[base + 1] = c.scalar;
    theta.segment(base + 2, q) = c.vec;
    first_group += c.scaling ? 1 : 0;
  }
  return ctx.units->Make(std::move(proj), first_group, static_cast<int>(sel.size()),
                         std::move(theta));
}

}  // namespace

std::unique_ptr<Nonlinearity> InitializeNetwork(const NetworkInit& ctx, const Eigen::MatrixXd& X,
                                                const Eigen::VectorXd& y, int units,
                                                const std::string& what) {
  RegressorProjection proj = RegressorProjection::Pca(X);
  const RowMatrix XQ = proj.Apply(X);
  if (ctx.units == nullptr || units == 0) {
    const Eigen::VectorXd coef = SolveLeastSquares(BaseColumns(XQ), y, what);
    if (ctx.units == nullptr) return std::make_unique<LinearMap>(std::move(proj), true, coef);
    return AssembleMap(ctx, std::move(proj), {}, {}, coef);
  }
  const std::vector<CandidateUnit> cand = MakeCandidates(ctx, XQ);
  Eigen::MatrixXd C = CandidateMatrix(ctx, cand, XQ);
  const std::vector<int> sel = ForwardSelect(
      BaseColumns(XQ), C, y, units,
      [&](const std::vector<int>& s, const Eigen::VectorXd& r) {
        if (ctx.progress && *ctx.progress)
          (*ctx.progress)(
              {"select", ctx.output, static_cast<int>(s.size()), 0.5 * r.squaredNorm()});
        return !Interrupted(ctx.interrupt);
      },
      ctx.threads);
  C.resize(0, 0);
  const Eigen::VectorXd coef = UnitCoefficients(ctx, XQ, y, cand, sel, what);
  return AssembleMap(ctx, std::move(proj), cand, sel, coef);
}

/// Unit count with the smallest one-step RMSE on the held-out data, searched
/// on a grid of about 20 counts up to max_units.
int ChooseUnits(const NetworkInit& ctx, const Eigen::MatrixXd& Xfit, const Eigen::VectorXd& yfit,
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
              UnitColumn(*ctx.units, cand[static_cast<std::size_t>(sel[k])], XQh);
    const double err = (yhold - pred).squaredNorm();
    if (sel.empty() || err < best_err) {
      best_err = err;
      best_units = static_cast<int>(sel.size());
    }
  };
  score({});
  ForwardSelect(
      BaseColumns(XQ), C, yfit, max_units,
      [&](const std::vector<int>& s, const Eigen::VectorXd&) {
        if (static_cast<int>(s.size()) % step == 0) score(s);
        return !Interrupted(ctx.interrupt);
      },
      ctx.threads);
  return best_units;
}

OutputFit FitNetworkOutput(const OutputFitProblem& p, const NetworkUnits* units, bool refine) {
  const NarxFitOptions& options = p.options;
  const NetworkInit init{units,    options.max_candidates, options.seed,
                         p.output, options.interrupt,      &options.progress,
                         p.threads};
  int count = p.units;
  if (count < 0) {
    const auto [fit, hold] = p.estimation.SplitByFraction(1.0 - options.holdout_fraction);
    const RegressionData a = BuildRegressors(fit, p.layout, p.output),
                         b = BuildRegressors(hold, p.layout, p.output);
    if (a.X.rows() < 2 || b.X.rows() < 1)
      throw InputError(
          fmt::format("too few samples to choose the unit count of output '{}'",
                      p.estimation.outputs()[static_cast<std::size_t>(p.output)].name));
    count = ChooseUnits(init, a.X, a.y, b.X, b.y, options.max_units, p.what);
  }
  OutputFit out;
  out.map = InitializeNetwork(init, p.data.X, p.data.y, count, p.what);
  out.initial = out.map->Clone();
  if (refine && options.max_iterations > 0 && !Interrupted(options.interrupt)) {
    RefineOptions lm{options.max_iterations, p.lm_threads, options.interrupt, options.progress};
    lm.normal_threads = p.threads;
    out.refine = RefinePrediction(*out.map, p.data, p.output, lm, &out.iterates);
    out.refined = true;
  }
  return out;
}

}  // namespace ugv
