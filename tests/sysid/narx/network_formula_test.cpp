// The network formulas against values computed by hand, the fast value-only
// path (Evaluate(x)) against the derivative path, and ExpBatch against
// std::exp.
//
// Tolerance: 1e-12 relative. The two paths differ only by the rounding of
// ExpBatch against std::exp (<= 2 ulp per unit) and of the order of the sum
// over units, i.e. by ~1e-16 times the sum of |unit terms|, not of |F|: where
// the units cancel to F ~ 0 (the thesis model predicts 0.0015 rad/s at rest
// from terms of ~100 rad/s) no other exp than the very same one could keep
// 1e-12 of |F| itself. So the paths are compared relative to max(|F|, 1)
// (the outputs' unit, rad/s for the thesis model), i.e. to 1e-12 absolute
// where |F| < 1; the hand-computed values, all of order 1, are met relative
// to |F|.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/sigmoidnet.h"
#include "ugv/sysid/narx/wavenet.h"

namespace ugv {
namespace {

constexpr double kRel = 1e-12;

// Both test networks live on the 2-dimensional regressor space with
//   r = (1, 2),  Q = [1 1; 0 1]  (rows: regressors, columns: directions), so
//   xq = (x - r) Q = (x0 - 1,  (x0 - 1) + (x1 - 2)).
// The three regressors used and their projections:
//   x = (1, 2): xq = (0, 0);   x = (2, 2): xq = (1, 1);   x = (3, 1): xq = (2, 1).
RegressorProjection HandProjection() {
  RegressorProjection p;
  p.mean = Eigen::Vector2d(1.0, 2.0);
  p.Q.resize(2, 2);
  p.Q << 1.0, 1.0, 0.0, 1.0;
  return p;
}

// Evaluates f at x through the value path and through the derivative path.
struct TwoPaths {
  double value, derivative;
};
TwoPaths Evaluate(const Nonlinearity& f, const Eigen::VectorXd& x) {
  const Eigen::VectorXd theta = f.parameters();  // a copy: an explicit theta
  Eigen::VectorXd dtheta(f.num_parameters()), dx(f.input_dim());
  return {f.Evaluate(x.data()), f.Evaluate(theta.data(), x.data(), dtheta.data(), dx.data())};
}

void ExpectRel(double actual, double expected, const std::string& what) {
  EXPECT_NEAR(actual, expected, kRel * std::abs(expected)) << what;
}

// Wavelet network, q = 2: d = 0.5, L = (2, -1),
//   scaling unit  a_s = 3,  b_s = 1, c_s = (0, 0):  a_s exp(-|z|^2/2),
//   wavelet unit  a_w = -2, b_w = 2, c_w = (1, 0):  a_w (2 - |z|^2) exp(-|z|^2/2),
// z = b (xq - c).
//   x = (1, 2), xq = (0, 0): linear 0.5;
//     scaling |z|^2 = 0, term 3;
//     wavelet z = 2 (-1, 0), |z|^2 = 4, term -2 (2 - 4) e^-2 = 4 e^-2;
//     F = 3.5 + 4 e^-2                   = 4.0413411329464504.
//   x = (2, 2), xq = (1, 1): linear 0.5 + 2 - 1 = 1.5;
//     scaling |z|^2 = 2, term 3 e^-1;
//     wavelet z = 2 (0, 1), |z|^2 = 4, term 4 e^-2;
//     F = 1.5 + 3 e^-1 + 4 e^-2          = 3.1449794564607783.
//   x = (3, 1), xq = (2, 1): linear 0.5 + 4 - 1 = 3.5;
//     scaling |z|^2 = 5, term 3 e^-2.5;
//     wavelet z = 2 (1, 1), |z|^2 = 8, term -2 (2 - 8) e^-4 = 12 e^-4;
//     F = 3.5 + 3 e^-2.5 + 12 e^-4       = 3.9660426625365068.
TEST(NetworkFormula, WaveletNetworkMatchesHandComputation) {
  Eigen::VectorXd theta(11);
  // d, L, {a, b, c} scaling, {a, b, c} wavelet
  theta << 0.5, 2.0, -1.0, 3.0, 1.0, 0.0, 0.0, -2.0, 2.0, 1.0, 0.0;
  const WaveletNetwork f(HandProjection(), 1, 1, theta);
  const std::vector<std::pair<Eigen::Vector2d, double>> cases = {{{1.0, 2.0}, 4.0413411329464504},
                                                                 {{2.0, 2.0}, 3.1449794564607783},
                                                                 {{3.0, 1.0}, 3.9660426625365068}};
  for (const auto& [x, expected] : cases) {
    const TwoPaths v = Evaluate(f, x);
    ExpectRel(v.value, expected, "value path");
    ExpectRel(v.derivative, expected, "derivative path");
  }
}

// Sigmoid network, q = 2: d = -1, L = (0.5, 0.25), s(z) = 1/(1 + e^-z),
//   unit 1  a = 2,  c = 0, b = (1, 0):  z = xq0,
//   unit 2  a = -1, c = 1, b = (1, 1):  z = xq0 + xq1 - 1.
//   x = (1, 2), xq = (0, 0): linear -1; z1 = 0, term 2 * 1/2 = 1;
//     z2 = -1, term -1/(1 + e);
//     F = -1/(1 + e)                                  = -0.2689414213699951.
//   x = (2, 2), xq = (1, 1): linear -1 + 0.5 + 0.25 = -0.25; z1 = 1, z2 = 1:
//     F = -0.25 + 2/(1 + e^-1) - 1/(1 + e^-1)
//       = -0.25 + 1/(1 + e^-1)                        = 0.4810585786300049.
//   x = (3, 1), xq = (2, 1): linear -1 + 1 + 0.25 = 0.25; z1 = 2, z2 = 2:
//     F = 0.25 + 1/(1 + e^-2)                         = 1.1307970779778826.
TEST(NetworkFormula, SigmoidNetworkMatchesHandComputation) {
  Eigen::VectorXd theta(11);
  // d, L, {a, c, b} unit 1, {a, c, b} unit 2
  theta << -1.0, 0.5, 0.25, 2.0, 0.0, 1.0, 0.0, -1.0, 1.0, 1.0, 1.0;
  const SigmoidNetwork f(HandProjection(), 2, theta);
  const std::vector<std::pair<Eigen::Vector2d, double>> cases = {{{1.0, 2.0}, -0.2689414213699951},
                                                                 {{2.0, 2.0}, 0.4810585786300049},
                                                                 {{3.0, 1.0}, 1.1307970779778826}};
  for (const auto& [x, expected] : cases) {
    const TwoPaths v = Evaluate(f, x);
    ExpectRel(v.value, expected, "value path");
    ExpectRel(v.derivative, expected, "derivative path");
  }
}

RegressorProjection RandomProjection(Rng& rng, int n) {
  Eigen::MatrixXd X(60, n);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.Normal();
  return RegressorProjection::Pca(X);
}

// Thesis-sized networks (q = 5, 80 units, more than one block of units) with
// dilations from 0.1 to 10, so that the exponentials range from 1 to 0 (also
// subnormal and exactly 0).
Eigen::VectorXd RandomTheta(Rng& rng, int q, int units, bool wavenet) {
  Eigen::VectorXd t(1 + q + units * (2 + q));
  for (Eigen::Index i = 0; i < t.size(); ++i) t(i) = rng.Uniform(-2.0, 2.0);
  for (int k = 0; k < units; ++k) {
    const int base = 1 + q + k * (2 + q);
    if (wavenet)
      t(base + 1) = std::pow(10.0, rng.Uniform(-1.0, 1.0));
    else
      for (int i = 0; i < q; ++i) t(base + 2 + i) *= std::pow(10.0, rng.Uniform(-1.0, 1.5));
  }
  return t;
}

// |a - b| <= 1e-12 max(|b|, 1) (see the file comment).
void ExpectAgree(double a, double b, const std::string& what) {
  EXPECT_NEAR(a, b, kRel * std::max(std::abs(b), 1.0)) << what;
}

void ExpectPathsAgree(const Nonlinearity& f, Rng& rng, const std::string& what) {
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd x(f.input_dim());
    for (int i = 0; i < x.size(); ++i) x(i) = 3.0 * rng.Normal();
    const TwoPaths v = Evaluate(f, x);
    ExpectAgree(v.value, v.derivative, what);
    // At an explicit theta without derivatives the code is the derivative
    // path's: the very same number.
    const Eigen::VectorXd theta = f.parameters();
    EXPECT_EQ(f.Evaluate(theta.data(), x.data(), nullptr, nullptr), v.derivative) << what;
  }
}

TEST(NetworkFormula, ValuePathEqualsDerivativePath) {
  Rng rng(21);
  RegressorProjection p = RandomProjection(rng, 5);
  const int q = p.dim();
  WaveletNetwork w(p, 7, 73, RandomTheta(rng, q, 80, true));
  SigmoidNetwork s(p, 80, RandomTheta(rng, q, 80, false));
  ExpectPathsAgree(w, rng, "wavenet");
  ExpectPathsAgree(s, rng, "sigmoidnet");

  // After set_parameters the packed copy is stale and the value path reads
  // theta directly; after Rescale and in a clone it is rebuilt. All agree.
  w.set_parameters(RandomTheta(rng, q, 80, true));
  s.set_parameters(RandomTheta(rng, q, 80, false));
  ExpectPathsAgree(w, rng, "wavenet after set_parameters");
  ExpectPathsAgree(s, rng, "sigmoidnet after set_parameters");
  ExpectPathsAgree(*w.Clone(), rng, "wavenet clone");
  RegressorScaling sc{Eigen::VectorXd::Constant(5, 0.3), Eigen::VectorXd::Constant(5, 2.0), 1.5,
                      4.0};
  w.Rescale(sc);
  s.Rescale(sc);
  ExpectPathsAgree(w, rng, "wavenet after Rescale");
  ExpectPathsAgree(s, rng, "sigmoidnet after Rescale");
}

TEST(NetworkFormula, ValuePathIsNanForNanRegressors) {
  Rng rng(22);
  RegressorProjection p = RandomProjection(rng, 3);
  const int q = p.dim();
  const WaveletNetwork w(p, 2, 3, RandomTheta(rng, q, 5, true));
  const SigmoidNetwork s(p, 5, RandomTheta(rng, q, 5, false));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d x(0.5, nan, 1.0);
  EXPECT_TRUE(std::isnan(w.Evaluate(x.data())));
  EXPECT_TRUE(std::isnan(s.Evaluate(x.data())));
}

// The thesis-preset model on its validation experiment: the value path used
// by Predict and Simulate against the derivative path, on the one-step
// regressors and on the free run's regressors (1e-12); and the two free runs
// where each path feeds back its own outputs: there the feedback (the model's
// y(t-1) gain) accumulates the per-sample rounding differences over the 2400
// samples, so those are compared to 1e-10 of max(|F|, 1).
TEST(NetworkFormula, ThesisModelValuePathEqualsDerivativePath) {
  const NarxModel model =
      LoadModel(std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json");
  const RoleSplit data =
      LoadManifestData(std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml");
  const Experiment& e = data.validation.experiments().front();
  const Eigen::MatrixXd predicted = model.Predict(e.u, e.y);
  const Eigen::MatrixXd simulated = model.Simulate(e.u, e.y);
  Eigen::MatrixXd free_run = e.y;  // the derivative path's free run
  const Eigen::Index lag = model.layout().max_lag();
  for (Eigen::Index t = lag; t < e.u.rows(); ++t)
    for (int i = 0; i < model.ny(); ++i) {
      const auto& terms = model.layout().terms(i);
      const Nonlinearity& f = model.map(i);
      Eigen::VectorXd x(static_cast<Eigen::Index>(terms.size()));
      Eigen::VectorXd x_free(x.size());
      Eigen::VectorXd x_sim(x.size());
      for (std::size_t c = 0; c < terms.size(); ++c) {
        const auto& term = terms[c];
        const Eigen::Index k = static_cast<Eigen::Index>(c);
        x(k) = term.is_output ? e.y(t - term.lag, term.channel) : e.u(t - term.lag, term.channel);
        x_free(k) =
            term.is_output ? free_run(t - term.lag, term.channel) : e.u(t - term.lag, term.channel);
        x_sim(k) = term.is_output ? simulated(t - term.lag, term.channel)
                                  : e.u(t - term.lag, term.channel);
      }
      const Eigen::VectorXd theta = f.parameters();
      Eigen::VectorXd dtheta(f.num_parameters());
      const double one_step = f.Evaluate(theta.data(), x.data(), dtheta.data(), nullptr);
      free_run(t, i) =
          model.limits().Apply(i, f.Evaluate(theta.data(), x_free.data(), dtheta.data(), nullptr));
      const double on_free_run =
          model.limits().Apply(i, f.Evaluate(theta.data(), x_sim.data(), dtheta.data(), nullptr));
      ExpectAgree(model.limits().Apply(i, predicted(t, i)), model.limits().Apply(i, one_step),
                  "one-step");
      ExpectAgree(simulated(t, i), on_free_run, "on the free run's regressors");
      EXPECT_NEAR(simulated(t, i), free_run(t, i), 1e-10 * std::max(std::abs(free_run(t, i)), 1.0))
          << "free run";
    }
}

TEST(NetworkFormula, ExpBatchMatchesStdExp) {
  std::vector<double> x;
  for (double v = -708.0; v <= 709.0; v += 1e-3) x.push_back(v);
  Rng rng(23);
  for (int k = 0; k < 100000; ++k) x.push_back(rng.Uniform(-1e-6, 1e-6));
  for (int k = 0; k < 100000; ++k) x.push_back(rng.Uniform(-50.0, 0.0));
  std::vector<double> e(x.size());
  ExpBatch(x.data(), e.data(), static_cast<int>(x.size()));
  double worst = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k)
    worst = std::max(worst, std::abs(e[k] - std::exp(x[k])) / std::exp(x[k]));
  EXPECT_LE(worst, 1e-15);  // the documented bound (about 2 ulp measured)

  // Subnormal results, underflow to 0, NaN, and in place.
  std::vector<double> y = {-720.0, -745.0, -745.2,
                           -746.0, -1e308, -std::numeric_limits<double>::infinity(),
                           0.0,    -0.0,   std::numeric_limits<double>::quiet_NaN()};
  const std::vector<double> y0 = y;
  ExpBatch(y.data(), y.data(), static_cast<int>(y.size()));
  for (std::size_t k = 0; k + 1 < y.size(); ++k)
    EXPECT_NEAR(y[k], std::exp(y0[k]), 1e-323) << "x = " << y0[k];
  EXPECT_TRUE(std::isnan(y.back()));
}

}  // namespace
}  // namespace ugv
