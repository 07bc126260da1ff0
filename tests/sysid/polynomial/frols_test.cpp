// FROLS and polynomial NARX: term recovery, the SysIdentPy DC-motor case
// study, the map's formula and derivatives, the structure search.

#include "ugv/sysid/polynomial/frols.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <set>
#include <string>

#include "sysid/sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/auto_select.h"
#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/polynomial/polynomial.h"
#include "ugv/sysid/polynomial/polynomial_search.h"

namespace ugv {
namespace {

// y(t) = 0.5 y(t-1) + 0.8 u(t-1) - 0.3 y(t-1) u(t-1) + 0.1 u(t-2)^2 + 0.2
// (regressors with na = 2, nb = 2, nk = 1: [y(t-1), y(t-2), u(t-1), u(t-2)]).
Dataset PolynomialSystem(double noise_fraction, std::uint64_t seed) {
  Dataset d = test::MakeDataset(
      2, 1500, 1, 1, seed, 1.0,
      [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        Eigen::VectorXd v(1);
        v[0] = 0.5 * y(t - 1, 0) + 0.8 * u(t - 1, 0) - 0.3 * y(t - 1, 0) * u(t - 1, 0) +
               0.1 * u(t - 2, 0) * u(t - 2, 0) + 0.2;
        return v;
      });
  if (noise_fraction > 0.0) {
    Rng rng(seed + 100);
    double ss = 0.0, n = 0.0;
    for (const auto& e : d.experiments()) {
      ss += e.y.squaredNorm();
      n += static_cast<double>(e.y.rows());
    }
    const double sigma = noise_fraction * std::sqrt(ss / n);
    for (auto& e : d.mutable_experiments())
      for (Eigen::Index t = 0; t < e.y.rows(); ++t) e.y(t, 0) += rng.Normal(0.0, sigma);
  }
  return d;
}

std::set<Monomial> TrueTerms() { return {{}, {0}, {2}, {0, 2}, {3, 3}}; }

NarxOrders Orders221() { return NarxOrders::Uniform(1, 1, 2, 2, 1); }

TEST(Frols, RecoversTheExactTermsOfANoiseFreePolynomialSystem) {
  const Dataset d = PolynomialSystem(0.0, 3);
  const RegressionData r = BuildRegressors(d, RegressorLayout(Orders221()), 0);
  FrolsOptions o;
  o.degree = 2;
  o.terms = 5;
  const FrolsResult f = Frols(r.X, r.y, o, "test");
  ASSERT_EQ(f.terms.size(), 5u);
  EXPECT_EQ(std::set<Monomial>(f.terms.begin(), f.terms.end()), TrueTerms());
  // Coefficients exact to 1e-9 (noise-free least squares).
  for (std::size_t k = 0; k < f.terms.size(); ++k) {
    const Monomial& m = f.terms[k];
    const double expected = m.empty()             ? 0.2
                            : m == Monomial{0}    ? 0.5
                            : m == Monomial{2}    ? 0.8
                            : m == Monomial{0, 2} ? -0.3
                                                  : 0.1;
    EXPECT_NEAR(f.coefficients[static_cast<Eigen::Index>(k)], expected, 1e-9);
  }
  // The error reduction ratios of the true terms explain all of y'y.
  double err = 0.0;
  for (double e : f.err) err += e;
  EXPECT_NEAR(err, 1.0, 1e-9);
}

TEST(Frols, ChoosesTheRightTermsAtOnePercentNoise) {
  const Dataset d = PolynomialSystem(0.01, 5);
  const RegressionData r = BuildRegressors(d, RegressorLayout(Orders221()), 0);
  FrolsOptions o;
  o.degree = 2;  // BIC, the default
  const FrolsResult f = Frols(r.X, r.y, o, "test");
  EXPECT_EQ(std::set<Monomial>(f.terms.begin(), f.terms.end()), TrueTerms());
  // The weaker penalties (at N = 3000) may add spurious terms, never drop a true one.
  for (InformationCriterion c :
       {InformationCriterion::kAic, InformationCriterion::kLilc, InformationCriterion::kFpe}) {
    o.criterion = c;
    const FrolsResult g = Frols(r.X, r.y, o, "test");
    const std::set<Monomial> chosen(g.terms.begin(), g.terms.end());
    for (const Monomial& m : TrueTerms()) EXPECT_TRUE(chosen.count(m)) << ToString(c);
  }
}

TEST(Frols, ForgettingFactorWeighsTheLatestSamples) {
  // y = a x with a = 1 in the first half and 2 in the second: ordinary least
  // squares lands in between, a short memory (lambda = 0.9) on the latest a.
  Eigen::MatrixXd X(200, 1);
  Eigen::VectorXd y(200);
  Rng rng(1);
  for (int i = 0; i < 200; ++i) {
    X(i, 0) = rng.Uniform(0.5, 1.5);
    y[i] = (i < 100 ? 1.0 : 2.0) * X(i, 0);
  }
  const std::vector<Monomial> terms{{0}};
  EXPECT_NEAR(PrefixCoefficients(X, y, terms, 1.0).back()[0], 1.5, 0.1);
  EXPECT_NEAR(PrefixCoefficients(X, y, terms, 0.9).back()[0], 2.0,
              1e-4);  // 0.9^100: the first half weighs 3e-5
  EXPECT_THROW(PrefixCoefficients(X, y, terms, 0.0), InputError);
}

TEST(Frols, InformationCriteriaAsSysIdentPyDefinesThem) {
  const double n = 100, k = 3, v = 0.5;
  const double fit = n * std::log(v);
  EXPECT_NEAR(InformationCriterionValue(InformationCriterion::kAic, n, k, v), fit + 6.0, 1e-12);
  EXPECT_NEAR(InformationCriterionValue(InformationCriterion::kBic, n, k, v), fit + 3 * std::log(n),
              1e-12);
  EXPECT_NEAR(InformationCriterionValue(InformationCriterion::kFpe, n, k, v),
              fit + n * std::log(103.0 / 97.0), 1e-12);
  EXPECT_NEAR(InformationCriterionValue(InformationCriterion::kLilc, n, k, v),
              fit + 6.0 * std::log(std::log(n)), 1e-12);
}

TEST(PolynomialMap, FormulaDerivativesAndNames) {
  // F = 2 + 3 x0 - x0 x1 + 0.5 x1^2 at x = (2, -1): 2 + 6 + 2 + 0.5 = 10.5.
  const PolynomialMap f(2, {{}, {0}, {0, 1}, {1, 1}}, Eigen::Vector4d(2, 3, -1, 0.5));
  const double x[2] = {2.0, -1.0};
  double dtheta[4], dx[2];
  EXPECT_NEAR(f.Evaluate(f.parameters().data(), x, dtheta, dx), 10.5, 1e-15);
  EXPECT_EQ(dtheta[0], 1.0);
  EXPECT_EQ(dtheta[1], 2.0);
  EXPECT_EQ(dtheta[2], -2.0);
  EXPECT_EQ(dtheta[3], 1.0);
  EXPECT_NEAR(dx[0], 3.0 - x[1], 1e-15);              // 3 - x1
  EXPECT_NEAR(dx[1], -x[0] + 2 * 0.5 * x[1], 1e-15);  // -x0 + x1
  const std::vector<std::string> names{"y(t-1)", "u(t-1)"};
  EXPECT_EQ(PolynomialMap::TermName({0, 1}, names), "y(t-1)*u(t-1)");
  EXPECT_EQ(PolynomialMap::TermName({1, 1}, names), "u(t-1)^2");
  EXPECT_EQ(PolynomialMap::TermName({}, names), "1");
  EXPECT_EQ(AllMonomials(2, 2).size(), 6u);  // 1, x0, x1, x0^2, x0 x1, x1^2
}

TEST(PolynomialMap, RescaleIsExact) {
  // A map fitted on x_s = x / 2, y_s = y / 4 equals y = 4 F_s(x / 2) after Rescale.
  PolynomialMap f(1, {{}, {0}, {0, 0}}, Eigen::Vector3d(1.0, 2.0, 3.0));
  const PolynomialMap scaled = f;
  RegressorScaling s{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 2.0), 0.0, 4.0};
  f.Rescale(s);
  for (double x : {-3.0, 0.5, 7.0}) {
    const double xs = x / 2.0;
    EXPECT_NEAR(f.Evaluate(&x), 4.0 * scaled.Evaluate(&xs), 1e-12);
  }
}

Dataset LoadDcMotor(bool validation) {
  DataSource src;
  src.path = std::string(UGV_SOURCE_DIR) + "/data/benchmarks/dc_motor_generator/generator_d500.csv";
  src.inputs = {validation ? "uVal" : "uEst"};
  src.outputs = {validation ? "yVal" : "yEst"};
  src.sample_time_s = 1.0;
  return LoadDataSource(src).estimation;
}

TEST(Frols, SysIdentPyDcMotorCaseStudy) {
  // SysIdentPy's case study: ylag = xlag = 5, degree 2, BIC, recursive least
  // squares with forgetting 0.98 (here the equivalent weighted least squares);
  // published: first terms y(k-1), x1(k-1)^2, y(k-2)^2, x1(k-1) y(k-1) and a
  // free-run RRSE of 0.0568 on the second half.
  const Dataset est = LoadDcMotor(false), val = LoadDcMotor(true);
  NarxFitOptions o;
  o.nonlinearity = NonlinearityType::kPolynomial;
  o.polynomial.degree = 2;
  o.polynomial.criterion = InformationCriterion::kBic;
  o.polynomial.forgetting = 0.98;
  o.output_limits = false;  // as SysIdentPy's free run
  const NarxOrders orders = NarxOrders::Uniform(1, 1, 5, 5, 1);
  const NarxModel m = FitNarx(est, orders, o);
  const auto& p = dynamic_cast<const PolynomialMap&>(m.map(0));
  ASSERT_GE(p.terms().size(), 4u);
  // Regressors: y(t-1..5) are 0..4, u(t-1..5) are 5..9. The input is binary
  // (0 or 5 V), so u^2 = 5 u: the terms u(t-1) and u(t-1)^2 are the same
  // column and either is "x1(k-1)^2".
  EXPECT_EQ(p.terms()[0], Monomial({0}));
  EXPECT_TRUE(p.terms()[1] == Monomial({5}) || p.terms()[1] == Monomial({5, 5}));
  EXPECT_EQ(p.terms()[2], Monomial({1, 1}));
  EXPECT_EQ(p.terms()[3], Monomial({0, 5}));
  const double rrse = EvaluateModel(m, val).outputs[0].nrmse_simulation;
  EXPECT_NEAR(rrse, 0.0568, 0.05 * 0.0568);  // within 5 % of the published figure
}

TEST(PolynomialSearch, DefaultsBeatTheDcMotorTargetOnEstimationChoicesOnly) {
  const Dataset est = LoadDcMotor(false), val = LoadDcMotor(true);
  NarxFitOptions base;
  const PolynomialChoice c = ChoosePolynomial(est, base, OrderSearch{});
  const NarxModel m = FitNarx(est, c.orders, PolynomialFitOptions(base, c));
  EXPECT_TRUE(std::isfinite(c.holdout_fit_pct));
  EXPECT_LE(EvaluateModel(m, val).outputs[0].nrmse_simulation, 0.052);
}

TEST(PolynomialMap, SavedModelPredictsTheSameAndRunsAsAPlant) {
  // A 2x2 polynomial model round-trips through the model file and steps as a plant.
  const Dataset d = test::MakeDataset(
      2, 400, 2, 2, 11, 1.0,
      [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        return Eigen::Vector2d(0.6 * y(t - 1, 0) + 0.4 * u(t - 1, 0) * u(t - 1, 1),
                               0.5 * y(t - 1, 1) + 0.3 * u(t - 1, 1) + 0.1 * u(t - 1, 0));
      });
  NarxFitOptions o;
  o.nonlinearity = NonlinearityType::kPolynomial;
  const NarxModel m = FitNarx(d, NarxOrders::Uniform(2, 2, 1, 1, 1), o);
  const std::string path = ::testing::TempDir() + "/poly_model_" +
                           std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                           ".json";
  SaveModel(path, m);
  const NarxModel back = LoadModel(path);
  const auto& e = d.experiments()[0];
  EXPECT_LT(
      (m.Simulate(e.u, e.y.topRows(1)) - back.Simulate(e.u, e.y.topRows(1))).cwiseAbs().maxCoeff(),
      1e-12);
  ModelPlant plant(back);
  const WheelSpeeds w = plant.Step({0.5, 0.5});
  EXPECT_TRUE(std::isfinite(w.left_rad_s) && std::isfinite(w.right_rad_s));
}

}  // namespace
}  // namespace ugv

namespace ugv {
namespace {

TEST(Interrupt, PolynomialFitAndSearchKeepAUsableModel) {
  std::atomic<bool> stop{true};
  const Dataset d = PolynomialSystem(0.01, 9);
  NarxFitOptions o;
  o.nonlinearity = NonlinearityType::kPolynomial;
  o.focus = Focus::kSimulation;
  o.interrupt = &stop;
  FitSummary s;
  const NarxModel m = FitNarx(d, Orders221(), o, &s);
  EXPECT_TRUE(s.interrupted);
  EXPECT_TRUE(std::isfinite(EvaluateModel(m, d).outputs[0].fit_simulation_pct));
  const PolynomialChoice c = ChoosePolynomial(d, o, OrderSearch{});
  EXPECT_TRUE(std::isfinite(c.holdout_error));
}

TEST(Interrupt, AutomaticChoiceStopsAfterTheCurrentFamilyAndFitsTheBest) {
  std::atomic<bool> stop{true};
  const Dataset d = PolynomialSystem(0.01, 9);
  NarxFitOptions o;
  o.interrupt = &stop;
  const AutoResult r = IdentifyAuto(d, DefaultFamilies(o), OrderSearch{});
  EXPECT_EQ(r.table.size(), 1u);  // the first family only
  EXPECT_TRUE(std::isfinite(EvaluateModel(r.model, d).outputs[0].fit_simulation_pct));
}

}  // namespace
}  // namespace ugv
