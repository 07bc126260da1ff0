#pragma once
// Polynomial NARX map (the model class of FROLS, Billings 2013 ch. 3, and of
// SysIdentPy's polynomial basis):
//
//   F(x) = sum_m theta_m prod_{j in T_m} x_j ,
//
// a sum of monomials of the raw regressors x (no centring or projection, so
// the coefficients read in the data's units). T_m is a multiset of regressor
// indices; the empty multiset is the constant term. E.g. with the regressors
// [y1(t-1), u1(t-1)] the term {0, 1} is y1(t-1)*u1(t-1), {1, 1} is u1(t-1)^2.

#include <vector>

#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv {

/// Regressor indices of one monomial, ascending; empty: the constant term.
using Monomial = std::vector<int>;

/// The "polynomial" family (the registry entry, nonlinearity_kind.h).
const NonlinearityKind& PolynomialMapKind();

class PolynomialMap final : public Nonlinearity {
 public:
  /// `regressors` is the regressor dimension; theta holds one coefficient per term.
  PolynomialMap(int regressors, std::vector<Monomial> terms, Eigen::VectorXd theta);
  std::string type() const override { return "polynomial"; }
  std::string Describe() const override;
  std::unique_ptr<Nonlinearity> Clone() const override {
    return std::make_unique<PolynomialMap>(*this);
  }
  int Size() const override { return static_cast<int>(terms_.size()); }
  double Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const override;
  using Nonlinearity::Evaluate;
  void Rescale(const RegressorScaling& s) override;
  nlohmann::json ToJson() const override;
  static std::unique_ptr<PolynomialMap> FromJson(const nlohmann::json& j, const std::string& where);

  const std::vector<Monomial>& terms() const { return terms_; }
  int degree() const;
  /// The term as text from regressor names, e.g. "y(t-1)*u(t-2)", "u(t-1)^2", "1".
  static std::string TermName(const Monomial& m, const std::vector<std::string>& regressor_names);

 private:
  std::vector<Monomial> terms_;
};

/// Every monomial of degree 0 .. `degree` in `regressors` variables (the
/// constant first, then by degree, lexicographic within a degree).
std::vector<Monomial> AllMonomials(int regressors, int degree);

}  // namespace ugv
