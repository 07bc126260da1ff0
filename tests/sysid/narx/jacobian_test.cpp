// Analytic Jacobians of the networks against central finite differences.

#include <gtest/gtest.h>

#include "ugv/core/rng.h"
#include "ugv/sysid/narx/nonlinearity.h"
#include "ugv/sysid/narx/sigmoidnet.h"
#include "ugv/sysid/narx/wavenet.h"

namespace ugv {
namespace {

RegressorProjection RandomProjection(Rng& rng, int n) {
  Eigen::MatrixXd X(50, n);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.Normal();
  return RegressorProjection::Pca(X);
}

Eigen::VectorXd RandomTheta(Rng& rng, int size) {
  Eigen::VectorXd t(size);
  for (int i = 0; i < size; ++i) t(i) = rng.Uniform(-1.0, 1.0);
  return t;
}

// Central differences with step h have error O(h^2); h = 1e-6 leaves
// ~1e-8 relative accuracy for these smooth functions.
void ExpectJacobiansMatch(const Nonlinearity& f, Rng& rng) {
  const int p = f.num_parameters(), n = f.input_dim();
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd x(n);
    for (int i = 0; i < n; ++i) x(i) = rng.Normal();
    Eigen::VectorXd dtheta(p), dx(n);
    const Eigen::VectorXd theta = f.parameters();
    f.Evaluate(theta.data(), x.data(), dtheta.data(), dx.data());
    const double h = 1e-6;
    for (int k = 0; k < p; ++k) {
      Eigen::VectorXd tp = theta, tm = theta;
      tp(k) += h;
      tm(k) -= h;
      const double fd = (f.Evaluate(tp.data(), x.data(), nullptr, nullptr) -
                         f.Evaluate(tm.data(), x.data(), nullptr, nullptr)) /
                        (2 * h);
      EXPECT_NEAR(dtheta(k), fd, 1e-7 * std::max(1.0, std::abs(fd))) << "parameter " << k;
    }
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      const double fd = (f.Evaluate(theta.data(), xp.data(), nullptr, nullptr) -
                         f.Evaluate(theta.data(), xm.data(), nullptr, nullptr)) /
                        (2 * h);
      EXPECT_NEAR(dx(i), fd, 1e-7 * std::max(1.0, std::abs(fd))) << "regressor " << i;
    }
  }
}

TEST(Jacobian, WaveletNetworkMatchesFiniteDifferences) {
  Rng rng(11);
  RegressorProjection p = RandomProjection(rng, 4);
  const int q = p.dim();
  Eigen::VectorXd theta = RandomTheta(rng, WaveletNetwork::ParameterCount(q, 5));
  WaveletNetwork f(std::move(p), 2, 3, theta);
  ExpectJacobiansMatch(f, rng);
}

TEST(Jacobian, SigmoidNetworkMatchesFiniteDifferences) {
  Rng rng(12);
  RegressorProjection p = RandomProjection(rng, 3);
  const int q = p.dim();
  SigmoidNetwork f(std::move(p), 4, RandomTheta(rng, SigmoidNetwork::ParameterCount(q, 4)));
  ExpectJacobiansMatch(f, rng);
}

TEST(Jacobian, LinearMapMatchesFiniteDifferences) {
  Rng rng(13);
  RegressorProjection p = RandomProjection(rng, 3);
  const int q = p.dim();
  LinearMap f(std::move(p), true, RandomTheta(rng, q + 1));
  ExpectJacobiansMatch(f, rng);
}

TEST(Jacobian, PcaProjectionWhitensTheRegressors) {
  Rng rng(14);
  Eigen::MatrixXd X(400, 3);
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    const double a = rng.Normal(), b = rng.Normal();
    X.row(r) << 3 * a + 1, a - 2 * b, 5.0;  // third column constant: dropped
  }
  const RegressorProjection p = RegressorProjection::Pca(X);
  EXPECT_EQ(p.dim(), 2);
  const Eigen::MatrixXd XQ = p.Apply(X);
  const Eigen::MatrixXd cov = XQ.transpose() * XQ / static_cast<double>(X.rows() - 1);
  EXPECT_LT((cov - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace ugv
