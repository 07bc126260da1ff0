#pragma once
// FROLS: forward regression with orthogonal least squares for polynomial
// NARX models (Billings 2013 §3.3; the method of SysIdentPy's FROLS and of the
// polynomial-NARX baselines of the nonlinear benchmarks).
//
// The candidate terms are all monomials of the regressors up to the given
// degree (polynomial.h), the constant included. Terms are chosen greedily by
// their error reduction ratio (forward_selection.h); after k terms the
// residual variance s_k^2 (of the least-squares fit on the chosen terms)
// gives the information criterion, as SysIdentPy defines it:
//
//   AIC(k)  = N ln s_k^2 + 2 k
//   BIC(k)  = N ln s_k^2 + k ln N
//   FPE(k)  = N ln s_k^2 + N ln((N + k) / (N - k))
//   LILC(k) = N ln s_k^2 + 2 k ln ln N
//
// with s_k^2 the (ddof 1) variance of the residual, and the model keeps the
// k at the criterion's first local minimum (as SysIdentPy does), or a given
// number of terms. Coefficients of the kept terms follow by least squares
// (QR), optionally exponentially weighted: sample i of N gets the weight
// lambda^(N-1-i) (lambda = 1: ordinary least squares; lambda < 1 favours the
// latest data, as a recursive least squares with forgetting factor lambda
// would, for plants that drift). Regressor columns are scaled internally
// (scale only: an offset would mix terms), so the selection is that of the
// raw data.

#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/polynomial/polynomial.h"

namespace ugv {

enum class InformationCriterion { kAic, kBic, kFpe, kLilc };
/// "aic", "bic", "fpe" or "lilc"; throws InputError naming `where` for anything else.
InformationCriterion ParseInformationCriterion(const std::string& text,
                                               const std::string& where = "criterion");
std::string ToString(InformationCriterion c);

struct FrolsOptions {
  int degree = 2;  ///< 1 .. 5
  InformationCriterion criterion = InformationCriterion::kBic;
  /// Largest number of terms considered (bounded by the candidates and by
  /// half the samples).
  int max_terms = 40;
  /// Keep exactly this many terms (the first ones chosen); 0: by the criterion.
  int terms = 0;
  double forgetting = 1.0;                       ///< lambda of the weighted least squares, (0, 1]
  const std::atomic<bool>* interrupt = nullptr;  ///< set to stop after the current term
  /// Called after each chosen term with the number of terms and the residual
  /// sum of squares (thread-safe if FROLS runs on several threads).
  std::function<void(int terms, double rss)> progress;
};

/// The greedy path: every term chosen, in order, up to max_terms.
struct FrolsPath {
  std::vector<Monomial> terms;
  std::vector<double> err;           ///< error reduction ratio of each term
  std::vector<double> residual_var;  ///< residual variance after 1, 2, ... terms
  bool interrupted = false;
};

struct FrolsResult {
  std::vector<Monomial> terms;    ///< kept terms, in the order chosen
  Eigen::VectorXd coefficients;   ///< one per kept term
  std::vector<double> err;        ///< error reduction ratio of each kept term
  std::vector<double> criterion;  ///< criterion value after 1, 2, ... chosen terms (the path)
  bool interrupted = false;
};

/// The path of y ~ monomials of the columns of X. Throws InputError (naming
/// `what`) if there are too few samples or too many candidates.
FrolsPath FrolsSelect(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const FrolsOptions& o,
                      const std::string& what);

/// Information criterion of a model of k terms on n samples with residual variance var.
double InformationCriterionValue(InformationCriterion c, double n, double k, double var);

/// Least-squares coefficients (weighted by `forgetting`) of every prefix of
/// `terms`: element k holds the k+1 coefficients of the first k+1 terms. One
/// QR serves all prefixes.
std::vector<Eigen::VectorXd> PrefixCoefficients(const Eigen::MatrixXd& X, const Eigen::VectorXd& y,
                                                const std::vector<Monomial>& terms,
                                                double forgetting);

/// Fits y = sum theta_m prod x_j over the monomials of the columns of X.
FrolsResult Frols(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const FrolsOptions& options,
                  const std::string& what);

/// The candidate matrix: one column per monomial, evaluated on the rows of X.
Eigen::MatrixXd MonomialColumns(const Eigen::MatrixXd& X, const std::vector<Monomial>& terms);

}  // namespace ugv
