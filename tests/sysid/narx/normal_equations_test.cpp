// The parallel parts of the NARX fit: Gram matrices, forward selection, the
// normal-equation Levenberg-Marquardt, and a whole fit, whose results must
// not depend on the thread count (nor on the CPU's vector width).

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <cstring>
#include <memory>

#include "sysid/sysid_test_util.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/forward_selection.h"
#include "ugv/sysid/narx/gram.h"
#include "ugv/sysid/narx/lm_run.h"
#include "ugv/sysid/narx/normal_lm.h"
#include "ugv/sysid/narx/wavenet.h"

namespace ugv {
namespace {

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

PanelMatrix RandomPanels(Eigen::Index rows, int cols, Eigen::MatrixXd* dense) {
  Rng rng(7);
  PanelMatrix a(rows, cols);
  dense->resize(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) a(r, c) = (*dense)(r, c) = rng.Normal();
  return a;
}

TEST(Gram, EqualsTheProductOfTheTransposeAndTheMatrix) {
  Eigen::MatrixXd dense;
  const PanelMatrix a = RandomPanels(3 * kGramRowBlock + 17, 29, &dense);
  const Eigen::MatrixXd g = Gram(a, 1);
  const Eigen::MatrixXd expected = dense.transpose() * dense;
  EXPECT_LE((g - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
  EXPECT_TRUE(SameBits(g, Eigen::MatrixXd(g.transpose())));
}

TEST(Gram, SameBitsForAnyThreadCountAndKernel) {
  Eigen::MatrixXd dense;
  const PanelMatrix a = RandomPanels(2 * kGramRowBlock + 5, 61, &dense);
  const Eigen::MatrixXd reference = Gram(a, 1, GramKernel::kBaseline);
  for (int threads : {1, 2, 3, 8})
    for (GramKernel k : {GramKernel::kBaseline, GramKernel::kAvx2, GramKernel::kAvx512}) {
      if (!GramKernelAvailable(k)) continue;
      EXPECT_TRUE(SameBits(Gram(a, threads, k), reference))
          << threads << " threads, kernel " << static_cast<int>(k);
    }
}

TEST(Gram, ChunksOfRowBlocksSumToTheWhole) {
  Eigen::MatrixXd dense;
  const Eigen::Index rows = 5 * kGramRowBlock + 9, chunk = 2 * kGramRowBlock;
  const PanelMatrix a = RandomPanels(rows, 19, &dense);
  GramSum sum(19);
  for (Eigen::Index r0 = 0; r0 < rows; r0 += chunk) {
    const Eigen::Index m = std::min(chunk, rows - r0);
    PanelMatrix part(chunk, 19);
    for (Eigen::Index r = 0; r < m; ++r)
      for (int c = 0; c < 19; ++c) part(r, c) = dense(r0 + r, c);
    sum.Add(part, m, 2);
  }
  EXPECT_TRUE(SameBits(sum.Result(), Gram(a, 1)));
}

// The selection as it was before its pass over the candidates was fused and
// threaded: the whole-matrix product and update of every step.
std::vector<int> ReferenceSelect(const Eigen::MatrixXd& base, Eigen::MatrixXd& cand,
                                 const Eigen::VectorXd& y, int k) {
  const Eigen::Index n = y.size();
  Eigen::VectorXd r = y;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(base);
  const Eigen::MatrixXd Qb = qr.householderQ() * Eigen::MatrixXd::Identity(n, base.cols());
  r -= Qb * (Qb.transpose() * y);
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
  }
  return selected;
}

TEST(ForwardSelect, SameSelectionAndBitsAsTheWholeMatrixStepsForAnyThreadCount) {
  Rng rng(3);
  // Row counts on both sides of Eigen's switch between matrix-vector kernels
  // (4000 rows), column counts leaving 0 .. 3 columns after the blocks of 4.
  for (const auto& [n, m] : {std::pair<int, int>{203, 13}, {230, 14}, {4100, 15}, {256, 16}}) {
    Eigen::MatrixXd base(n, 2), cand(n, m);
    Eigen::VectorXd y(n), residual_ref, residual;
    for (Eigen::Index i = 0; i < base.size(); ++i) base.data()[i] = rng.Normal();
    for (Eigen::Index i = 0; i < cand.size(); ++i) cand.data()[i] = rng.Normal();
    for (Eigen::Index i = 0; i < n; ++i)
      y(i) = cand(i, 3) - 0.5 * cand(i, 7) + 0.1 * cand(i, 1) + 0.01 * rng.Normal();
    Eigen::MatrixXd ref = cand;
    const std::vector<int> expected = ReferenceSelect(base, ref, y, 6);
    for (int threads : {1, 2, 3}) {
      Eigen::MatrixXd c = cand;
      const std::vector<int> sel = ForwardSelect(base, c, y, 6, nullptr, threads);
      EXPECT_EQ(sel, expected) << n << " x " << m << ", " << threads << " threads";
      EXPECT_TRUE(SameBits(c, ref)) << n << " x " << m << ", " << threads << " threads";
    }
  }
}

// A wavelet network of 60 units on two regressors (243 parameters, above
// kNormalEquationsAbove), on noisy data from the same network at other
// parameters.
struct NetworkProblem {
  NetworkProblem() {
    Rng rng(5);
    const int units = 60;
    Eigen::VectorXd truth(WaveletNetwork::ParameterCount(2, units));
    truth.head(3) << 0.1, 0.2, -0.1;
    for (int k = 0; k < units; ++k)
      truth.segment(3 + 4 * k, 4) << rng.Normal(), rng.Uniform(0.5, 2.0), rng.Uniform(-2.0, 2.0),
          rng.Uniform(-2.0, 2.0);
    map = std::make_unique<WaveletNetwork>(RegressorProjection::Identity(2), 10, units - 10, truth);
    X.resize(2600, 2);  // more rows than the solver evaluates at once
    y.resize(2600);
    for (Eigen::Index t = 0; t < X.rows(); ++t) {
      X(t, 0) = rng.Uniform(-2.0, 2.0);
      X(t, 1) = rng.Uniform(-2.0, 2.0);
      y(t) = map->Evaluate(X.row(t).data()) + 0.01 * rng.Normal();
    }
    Eigen::VectorXd start = truth;
    for (Eigen::Index i = 0; i < start.size(); ++i) start(i) += 0.05 * rng.Normal();
    map->set_parameters(start);
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X;
  Eigen::VectorXd y;
  std::unique_ptr<WaveletNetwork> map;
};

class MapResiduals final : public DenseResiduals {
 public:
  explicit MapResiduals(const NetworkProblem& p) : p_(p) {}
  Eigen::Index rows() const override { return p_.X.rows(); }
  int parameters() const override { return p_.map->num_parameters(); }
  bool Evaluate(const double* theta, Eigen::Index begin, Eigen::Index end, double* r,
                PanelMatrix* jacobian, Eigen::Index first_row) const override {
    Eigen::VectorXd d(parameters());
    for (Eigen::Index t = begin; t < end; ++t) {
      r[t - begin] = p_.y(t) - p_.map->Evaluate(theta, p_.X.row(t).data(),
                                                jacobian ? d.data() : nullptr, nullptr);
      if (jacobian)
        for (int k = 0; k < parameters(); ++k) (*jacobian)(first_row + t - begin, k) = -d(k);
    }
    return true;
  }

 private:
  const NetworkProblem& p_;
};

class MapCost final : public ceres::CostFunction {
 public:
  explicit MapCost(const NetworkProblem& p) : p_(p) {
    set_num_residuals(static_cast<int>(p.X.rows()));
    mutable_parameter_block_sizes()->push_back(p.map->num_parameters());
  }
  bool Evaluate(double const* const* theta, double* r, double** jacobians) const override {
    const int n = p_.map->num_parameters();
    for (Eigen::Index t = 0; t < p_.X.rows(); ++t) {
      double* row = jacobians && jacobians[0] ? jacobians[0] + t * n : nullptr;
      r[t] = p_.y(t) - p_.map->Evaluate(theta[0], p_.X.row(t).data(), row, nullptr);
      if (row)
        for (int k = 0; k < n; ++k) row[k] = -row[k];
    }
    return true;
  }

 private:
  const NetworkProblem& p_;
};

TEST(NormalLm, FollowsTheCeresSolveItReplaces) {
  const NetworkProblem p;
  ASSERT_GT(p.map->num_parameters(), kNormalEquationsAbove);
  // Ten iterations, accepted and rejected ones; the two agree to about 1e-11
  // (on a start far from the optimum the search itself amplifies rounding, in
  // Ceres as much: it then changes when the rows are merely reordered).
  const RefineOptions o{10, 1, nullptr, nullptr};
  Eigen::VectorXd theta_ceres = p.map->parameters();
  ceres::Problem problem;
  problem.AddResidualBlock(new MapCost(p), nullptr, theta_ceres.data());
  LmMonitor ceres_monitor("lm-pred", 0, o);
  const RefineResult ceres = RunLm(problem, o.max_iterations, 1, &ceres_monitor);
  for (int threads : {1, 3}) {
    Eigen::VectorXd theta = p.map->parameters();
    LmMonitor monitor("lm-pred", 0, o);
    const RefineResult r = RunNormalLm(MapResiduals(p), theta, o.max_iterations, threads, &monitor);
    EXPECT_EQ(r.termination, ceres.termination);
    EXPECT_EQ(r.iterations, ceres.iterations);
    EXPECT_NEAR(r.initial_cost, ceres.initial_cost, 1e-12 * ceres.initial_cost);
    EXPECT_NEAR(r.final_cost, ceres.final_cost, 1e-9 * ceres.final_cost);
    EXPECT_LE((theta - theta_ceres).norm(), 1e-8 * theta_ceres.norm());
  }
}

TEST(WaveletNetwork, BatchOfRowsAgreesWithEvaluate) {
  const NetworkProblem p;
  const int rows = 40, n = p.map->num_parameters();
  Eigen::VectorXd theta = p.map->parameters();
  theta(5) += 0.01;  // not the map's own parameters
  std::vector<double> f(rows), d(static_cast<std::size_t>(rows * n));
  p.map->EvaluateRows(theta.data(), p.X.data(), p.X.cols(), rows, f.data(), d.data());
  Eigen::VectorXd grad(n);
  for (int t = 0; t < rows; ++t) {
    const double v = p.map->Evaluate(theta.data(), p.X.row(t).data(), grad.data(), nullptr);
    EXPECT_NEAR(f[static_cast<std::size_t>(t)], v, 1e-14 * (1.0 + std::abs(v)));
    for (int k = 0; k < n; ++k)
      EXPECT_NEAR(d[static_cast<std::size_t>(t * n + k)], grad(k),
                  1e-13 * (1.0 + std::abs(grad(k))));
  }
}

// Two coupled outputs, 45 units each on four regressors (1 + 4 + 45 * 6 = 275
// parameters per output): the candidate pools, forward selection and the
// normal-equation refinement all run on the threads.
Eigen::VectorXd TwoOutputStep(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
  Eigen::VectorXd next(2);
  next(0) = 0.7 * y(t - 1, 0) + std::tanh(u(t - 1, 0) + 0.3 * u(t - 1, 1));
  next(1) = 0.5 * y(t - 1, 1) + 0.4 * std::sin(u(t - 1, 1)) * u(t - 1, 0);
  return next;
}

TEST(NarxFit, SameModelForAnyThreadCount) {
  const Dataset d = test::MakeDataset(2, 1100, 2, 2, 9, 1.0, TwoOutputStep, 1);
  const NarxOrders orders = NarxOrders::Uniform(2, 2, 1, 1, 1);
  NarxFitOptions o;
  o.units = {45};
  o.max_iterations = 6;
  o.max_candidates = 200;
  o.seed = 4;
  std::string first;
  for (int threads : {1, 2, 3}) {
    o.threads = threads;
    const NarxModel m = FitNarx(d, orders, o);
    ASSERT_GT(m.map(0).num_parameters(), kNormalEquationsAbove);
    const std::string json = ModelToJson(m).dump();
    if (first.empty())
      first = json;
    else
      EXPECT_EQ(json, first) << threads << " threads";
  }
}

}  // namespace
}  // namespace ugv
