#pragma once
// Sigmoid network, the structure of MATLAB's idSigmoidNetwork (ridge units):
//
//   F(x) = d + xq L + sum_k a_k s(xq b_k - c_k),   s(z) = 1 / (1 + exp(-z)),
//   xq = (x - r) Q,
//
// with a direction/dilation vector b_k (q) and a scalar translation c_k per unit.
// theta = [d, L (q), {a_k, c_k, b_k (q)} for each unit].
//
// The value-only path (Evaluate(x), used by Simulate / Predict / ModelPlant)
// runs on a copy of the unit parameters laid out by field (a_k, c_k and
// b_k,i as contiguous arrays over k), so the loops over units vectorise, and
// uses ExpBatch (wavenet.h) instead of std::exp, and four partial sums over
// the units. It differs from the derivative path by rounding only, ~1e-16 of
// the sum of |a_k s_k| (tests/sysid/narx/network_formula_test.cpp).

#include <vector>

#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv {

/// The "sigmoidnet" family (the registry entry, nonlinearity_kind.h).
const NonlinearityKind& SigmoidNetworkKind();

class SigmoidNetwork final : public Nonlinearity {
 public:
  SigmoidNetwork(RegressorProjection p, int units, Eigen::VectorXd theta);
  std::string type() const override { return "sigmoidnet"; }
  std::string Describe() const override;
  std::unique_ptr<Nonlinearity> Clone() const override {
    return std::make_unique<SigmoidNetwork>(*this);
  }
  int Size() const override { return units(); }
  double Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const override;
  using Nonlinearity::Evaluate;
  void Rescale(const RegressorScaling& s) override {
    FoldIntoProjection(s);
    ScaleLinearOutput(s, units(), 2 + projection_.dim());
    Pack();
  }
  nlohmann::json ToJson() const override;
  static std::unique_ptr<SigmoidNetwork> FromJson(const nlohmann::json& j,
                                                  const std::string& where);

  int units() const { return units_; }
  static int ParameterCount(int q, int units) { return 1 + q + units * (2 + q); }

 private:
  /// F(x) at theta_ without derivatives (see the file comment).
  double EvaluateValue(const double* x) const;
  /// Rebuilds the packed arrays from theta_.
  void Pack();
  void ParametersChanged() override { Pack(); }

  int units_;
  std::vector<double> packed_a_;  ///< a_k
  std::vector<double> packed_c_;  ///< c_k
  std::vector<double> packed_b_;  ///< b_k,i at [i * units() + k]
};

}  // namespace ugv
