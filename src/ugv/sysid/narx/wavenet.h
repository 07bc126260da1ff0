#pragma once
// Wavelet network, the structure of MATLAB's idWaveletNetwork (docs/identification.md,
// thesis §2.3.2, eq. 2.12-2.14):
//
//   F(x) = d + xq L + sum_s a_s f(b_s (xq - c_s)) + sum_w a_w g(b_w (xq - c_w)),
//   xq = (x - r) Q,
//   f(z) = exp(-|z|^2 / 2)                  radial scaling function,
//   g(z) = (q - |z|^2) exp(-|z|^2 / 2)      "Mexican hat" wavelet, q = dim z,
//
// with scalar dilations b and translations c (q-vectors) per unit.
// theta = [d, L (q), {a_s, b_s, c_s (q)} for each scaling unit,
//          {a_w, b_w, c_w (q)} for each wavelet].
//
// The value-only path (Evaluate(x), used by Simulate / Predict / ModelPlant)
// runs on a copy of the unit parameters laid out by field (a_k, b_k^2 and
// c_k,i as contiguous arrays over k), so the loops over units vectorise, and
// uses ExpBatch below instead of std::exp, and four partial sums over the
// units. It differs from the derivative path by rounding only, ~1e-16 of the
// sum of |a_k h_k| (tests/sysid/narx/network_formula_test.cpp).

#include <vector>

#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv {

/// out[i] = exp(x[i]) for x[i] <= 709 (NaN stays NaN; exp(-inf) = 0). A loop
/// the compiler vectorises (std::exp does not): x = m ln2 + r with
/// |r| <= ln2/2 (Cody-Waite, ln2 split in two), exp(r) by its Taylor
/// polynomial of degree 12 (remainder <= |r|^13/13! e^|r| / e^r <= 3.4e-16
/// relative), times 2^m built in the exponent bits. Relative error against
/// std::exp <= 1e-15 where the result is normal (x >= -708; tested), absolute
/// error <= 1e-323 below; `x` and `out` may be the same array.
void ExpBatch(const double* x, double* out, int n);

/// The "wavenet" family (the registry entry, nonlinearity_kind.h).
const NonlinearityKind& WaveletNetworkKind();

class WaveletNetwork final : public Nonlinearity {
 public:
  WaveletNetwork(RegressorProjection p, int scaling_units, int wavelet_units,
                 Eigen::VectorXd theta);
  std::string type() const override { return "wavenet"; }
  std::string Describe() const override;
  std::unique_ptr<Nonlinearity> Clone() const override {
    return std::make_unique<WaveletNetwork>(*this);
  }
  int Size() const override { return units(); }
  double Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const override;
  using Nonlinearity::Evaluate;
  /// Per row the derivative path's operations in its order, each step a loop
  /// over the units, with ExpBatch for the exponential.
  void EvaluateRows(const double* theta, const double* x, Eigen::Index stride, int rows, double* f,
                    double* dtheta) const override;
  void Rescale(const RegressorScaling& s) override {
    FoldIntoProjection(s);
    ScaleLinearOutput(s, units(), 2 + projection_.dim());
    Pack();
  }
  nlohmann::json ToJson() const override;
  static std::unique_ptr<WaveletNetwork> FromJson(const nlohmann::json& j,
                                                  const std::string& where);

  int scaling_units() const { return scaling_units_; }
  int wavelet_units() const { return wavelet_units_; }
  int units() const { return scaling_units_ + wavelet_units_; }
  /// Parameters per unit: coefficient, dilation, translation.
  int unit_size() const { return 2 + projection_.dim(); }
  static int ParameterCount(int q, int units) { return 1 + q + units * (2 + q); }

 private:
  /// F(x) at theta_ without derivatives (see the file comment).
  double EvaluateValue(const double* x) const;
  /// EvaluateRows (a virtual function cannot be compiled for several targets).
  void EvaluateBatch(const double* theta, const double* x, Eigen::Index stride, int rows, double* f,
                     double* dtheta) const;
  /// Rebuilds the packed arrays from theta_.
  void Pack();
  void ParametersChanged() override { Pack(); }

  int scaling_units_;
  int wavelet_units_;
  std::vector<double> packed_a_;   ///< a_k
  std::vector<double> packed_b2_;  ///< b_k^2
  std::vector<double> packed_c_;   ///< c_k,i at [i * units() + k]
};

}  // namespace ugv
