#include "ugv/sysid/polynomial/frols.h"

#include <fmt/format.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/sysid/narx/forward_selection.h"

namespace ugv {

InformationCriterion ParseInformationCriterion(const std::string& text, const std::string& where) {
  if (text == "aic") return InformationCriterion::kAic;
  if (text == "bic") return InformationCriterion::kBic;
  if (text == "fpe") return InformationCriterion::kFpe;
  if (text == "lilc") return InformationCriterion::kLilc;
  throw InputError(fmt::format("{}: '{}' is not one of aic, bic, fpe, lilc", where, text));
}

std::string ToString(InformationCriterion c) {
  switch (c) {
    case InformationCriterion::kAic:
      return "aic";
    case InformationCriterion::kBic:
      return "bic";
    case InformationCriterion::kFpe:
      return "fpe";
    case InformationCriterion::kLilc:
      return "lilc";
  }
  return "?";
}

Eigen::MatrixXd MonomialColumns(const Eigen::MatrixXd& X, const std::vector<Monomial>& terms) {
  Eigen::MatrixXd P(X.rows(), static_cast<Eigen::Index>(terms.size()));
  for (std::size_t m = 0; m < terms.size(); ++m) {
    auto col = P.col(static_cast<Eigen::Index>(m));
    col.setOnes();
    for (int j : terms[m]) col.array() *= X.col(j).array();
  }
  return P;
}

double InformationCriterionValue(InformationCriterion c, double n, double k, double var) {
  const double fit = n * std::log(std::max(var, 1e-300));
  switch (c) {
    case InformationCriterion::kAic:
      return fit + 2.0 * k;
    case InformationCriterion::kBic:
      return fit + k * std::log(n);
    case InformationCriterion::kFpe:
      return k < n ? fit + n * std::log((n + k) / (n - k))
                   : std::numeric_limits<double>::infinity();
    case InformationCriterion::kLilc:
      return fit + 2.0 * k * std::log(std::log(n));
  }
  return fit;
}

namespace {

/// Per-column RMS (1 for a zero column): the internal scale of the regressors.
Eigen::VectorXd ColumnScale(const Eigen::MatrixXd& X) {
  Eigen::VectorXd scale(X.cols());
  const double n = static_cast<double>(std::max<Eigen::Index>(1, X.rows()));
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const double rms = X.col(j).norm() / std::sqrt(n);
    scale[j] = rms > 0.0 && std::isfinite(rms) ? rms : 1.0;
  }
  return scale;
}

}  // namespace

FrolsPath FrolsSelect(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const FrolsOptions& o,
                      const std::string& what) {
  if (o.degree < 1 || o.degree > 5)
    throw InputError(fmt::format("polynomial degree {} is outside 1 .. 5", o.degree));
  if (o.max_terms < 1) throw InputError("maximum number of polynomial terms must be >= 1");
  const Eigen::Index n = X.rows();
  if (n < 4) throw InputError(fmt::format("too few samples: {} has {} usable samples", what, n));
  // Scale only: each candidate column is then a scaled raw monomial, and the
  // error reduction ratio does not depend on the scale of a column.
  const Eigen::MatrixXd Xs = X * ColumnScale(X).cwiseInverse().asDiagonal();
  const std::vector<Monomial> all = AllMonomials(static_cast<int>(X.cols()), o.degree);
  if (all.size() > 20000)
    throw InputError(fmt::format(
        "{}: {} candidate terms (regressors {} at degree {}); use smaller lags or degree", what,
        all.size(), X.cols(), o.degree));
  Eigen::MatrixXd cand = MonomialColumns(Xs, all);
  const int k_max = static_cast<int>(std::min<Eigen::Index>(
      {static_cast<Eigen::Index>(o.max_terms), static_cast<Eigen::Index>(all.size()), n / 2}));
  const double yy = y.squaredNorm();
  const double dn = static_cast<double>(n);
  FrolsPath path;
  double last_rss = yy;
  const std::vector<int> chosen = ForwardSelect(
      Eigen::MatrixXd(n, 0), cand, y, k_max,
      [&](const std::vector<int>& sel, const Eigen::VectorXd& r) {
        const double rss = r.squaredNorm();
        path.err.push_back(yy > 0.0 ? (last_rss - rss) / yy : 0.0);
        last_rss = rss;
        const double mean = r.mean();
        path.residual_var.push_back((rss - dn * mean * mean) / std::max(1.0, dn - 1.0));
        if (o.progress) o.progress(static_cast<int>(sel.size()), rss);
        return !(o.interrupt && o.interrupt->load());
      });
  path.interrupted = o.interrupt && o.interrupt->load();
  if (chosen.empty())
    throw InputError(fmt::format("{}: no polynomial term explains the data (all zero?)", what));
  for (int c : chosen) path.terms.push_back(all[static_cast<std::size_t>(c)]);
  return path;
}

std::vector<Eigen::VectorXd> PrefixCoefficients(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                                const std::vector<Monomial>& terms,
                                                double forgetting) {
  if (!(forgetting > 0.0 && forgetting <= 1.0))
    throw InputError(fmt::format("forgetting factor {} is outside (0, 1]", forgetting));
  const Eigen::VectorXd scale = ColumnScale(X);
  Eigen::MatrixXd A = MonomialColumns(X * scale.cwiseInverse().asDiagonal(), terms);
  Eigen::VectorXd b = y;
  if (forgetting < 1.0) {
    const Eigen::Index n = X.rows();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double w = std::pow(forgetting, 0.5 * static_cast<double>(n - 1 - i));
      A.row(i) *= w;
      b[i] *= w;
    }
  }
  // Plain Householder QR keeps the column order, so the leading k x k block
  // of R and the first k entries of Q'b solve the problem of the first k terms.
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::Index k_max = std::min<Eigen::Index>(A.cols(), A.rows());
  const Eigen::VectorXd qtb = qr.householderQ().adjoint() * b;
  const Eigen::MatrixXd R =
      qr.matrixQR().topLeftCorner(k_max, k_max).triangularView<Eigen::Upper>();
  std::vector<Eigen::VectorXd> out;
  for (Eigen::Index k = 1; k <= k_max; ++k) {
    Eigen::VectorXd theta = R.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(qtb.head(k));
    for (Eigen::Index m = 0; m < k; ++m) {
      double div = 1.0;
      for (int j : terms[static_cast<std::size_t>(m)]) div *= scale[j];
      theta[m] /= div;
    }
    out.push_back(std::move(theta));
  }
  return out;
}

FrolsResult Frols(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const FrolsOptions& o,
                  const std::string& what) {
  if (o.terms < 0) throw InputError("the number of polynomial terms must be >= 0");
  FrolsOptions select = o;
  if (o.terms > 0) select.max_terms = o.terms;
  FrolsPath path = FrolsSelect(X, y, select, what);
  FrolsResult r;
  const double n = static_cast<double>(X.rows());
  // The criterion judges the estimator actually used: with forgetting, the
  // residuals of the weighted fit of each prefix.
  std::vector<Eigen::VectorXd> prefix;
  if (o.forgetting < 1.0) prefix = PrefixCoefficients(X, y, path.terms, o.forgetting);
  for (std::size_t k = 0; k < path.residual_var.size(); ++k) {
    double var = path.residual_var[k];
    if (!prefix.empty()) {
      const std::vector<Monomial> head(path.terms.begin(),
                                       path.terms.begin() + static_cast<std::ptrdiff_t>(k + 1));
      const Eigen::VectorXd e = y - MonomialColumns(X, head) * prefix[k];
      var = (e.array() - e.mean()).square().sum() / std::max(1.0, n - 1.0);
    }
    r.criterion.push_back(
        InformationCriterionValue(o.criterion, n, static_cast<double>(k + 1), var));
  }
  std::size_t keep = path.terms.size();
  if (o.terms == 0)
    for (std::size_t k = 1; k < r.criterion.size(); ++k)
      if (r.criterion[k] > r.criterion[k - 1]) {  // first local minimum
        keep = k;
        break;
      }
  r.terms.assign(path.terms.begin(), path.terms.begin() + static_cast<std::ptrdiff_t>(keep));
  r.err.assign(path.err.begin(), path.err.begin() + static_cast<std::ptrdiff_t>(keep));
  r.coefficients = PrefixCoefficients(X, y, r.terms, o.forgetting).back();
  r.interrupted = path.interrupted;
  return r;
}

}  // namespace ugv
