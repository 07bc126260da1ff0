#include "ugv/sysid/metrics/residuals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "sysid/sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/narx/nonlinearity.h"

namespace ugv {
namespace {

// y(t) = 0.5 u(t-1) as a one-input one-output ARX (na = 0, nb = 1, nk = 1).
NarxModel StaticGainModel() {
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  maps.push_back(std::make_unique<LinearMap>(RegressorProjection::Identity(1), false,
                                             Eigen::VectorXd::Constant(1, 0.5)));
  return NarxModel(ModelStructure::kArx, 1.0, {{"u1", ""}}, {{"y1", ""}},
                   NarxOrders::Uniform(1, 1, 0, 1, 1), std::move(maps));
}

// Three experiments of y(t) = 0.5 u(t-1) + v(t), with v(t) = a v(t-1) + w(t),
// w white Gaussian: StaticGainModel's residual is exactly v.
Dataset NoisyData(double a, std::uint64_t seed) {
  auto rng = std::make_shared<Rng>(seed + 1000);  // not the input stream of MakeDataset
  return test::MakeDataset(
      3, 2000, 1, 1, seed, 1.0,
      [rng, a](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        const double v_prev = t >= 2 ? y(t - 1, 0) - 0.5 * u(t - 2, 0) : 0.0;
        return Eigen::VectorXd::Constant(1, 0.5 * u(t - 1, 0) + a * v_prev + 0.1 * rng->Normal());
      },
      1);
}

std::vector<Channel> Channels(const char* prefix, int n) {
  std::vector<Channel> c;
  for (int k = 0; k < n; ++k) c.push_back({fmt::format("{}{}", prefix, k + 1), ""});
  return c;
}

// Each lag is tested at 1 %, so truly white residuals pass all 25 lags only
// with probability 0.99^25 = 78 %: seed 1 is one that does (seeds 3 and 5 show
// one marginal lag, as MATLAB's `resid` would for the same numbers). The
// calibration of the bound itself is checked over many seeds below.
TEST(Residuals, WhiteGaussianResidualsAreWhiteAndIndependentOfInputs) {
  const Dataset d = NoisyData(0.0, 1);
  const ResidualAnalysis r = AnalyseResiduals(StaticGainModel(), d);
  EXPECT_EQ(r.samples, 3 * (2000 - 1));  // the first max_lag = 1 sample of each is left out
  EXPECT_EQ(r.experiments, 3);
  EXPECT_NEAR(r.bound_99, 2.576 / std::sqrt(3.0 * 1999), 1e-15);
  ASSERT_EQ(r.outputs.size(), 1u);
  const OutputResiduals& o = r.outputs[0];
  ASSERT_EQ(o.autocorrelation.size(), kDefaultResidualLags + 1);
  EXPECT_NEAR(o.autocorrelation(0), 1.0, 1e-12);
  EXPECT_NEAR(o.residual_std, 0.1, 0.005);
  EXPECT_TRUE(o.white) << o.whiteness.outside << " lags outside, max " << o.whiteness.max_abs;
  EXPECT_EQ(o.whiteness.tested, kDefaultResidualLags);
  ASSERT_EQ(o.cross.size(), 1u);
  EXPECT_EQ(o.cross[0].r.size(), 2 * kDefaultResidualLags + 1);
  EXPECT_TRUE(o.independent_of_inputs)
      << o.input_dependence.outside << " lags outside, max " << o.input_dependence.max_abs;
  EXPECT_NE(FormatResiduals("residuals", r).find("y1: white"), std::string::npos)
      << FormatResiduals("residuals", r);
}

// The bound is calibrated: over many white residual series, about 1 % of the
// lags fall outside it (binomial, 200 x 25 lags: 1 % +- 0.14 %).
TEST(Residuals, BoundHoldsNinetyNinePercentOfWhiteLags) {
  Rng rng(9);
  int outside = 0, tested = 0;
  for (int rep = 0; rep < 200; ++rep) {
    std::vector<ResidualSegment> segments(1);
    segments[0].e.resize(1000, 1);
    segments[0].u.resize(1000, 1);
    for (int t = 0; t < 1000; ++t) {
      segments[0].e(t, 0) = rng.Normal();
      segments[0].u(t, 0) = rng.Normal();
    }
    const ResidualAnalysis r = AnalyseResiduals(segments, Channels("u", 1), Channels("e", 1));
    outside += r.outputs[0].whiteness.outside;
    tested += r.outputs[0].whiteness.tested;
  }
  const double rate = static_cast<double>(outside) / tested;
  EXPECT_GT(rate, 0.005);
  EXPECT_LT(rate, 0.02);
}

TEST(Residuals, IgnoredAr1DynamicsAreNotWhite) {
  const ResidualAnalysis r = AnalyseResiduals(StaticGainModel(), NoisyData(0.8, 4));
  const OutputResiduals& o = r.outputs[0];
  EXPECT_FALSE(o.white);
  EXPECT_EQ(o.whiteness.max_abs_tau, 1);
  // An AR(1) residual has r_ee(tau) = a^tau.
  EXPECT_NEAR(o.autocorrelation(1), 0.8, 0.03);
  EXPECT_NEAR(o.autocorrelation(2), 0.64, 0.04);
  EXPECT_GT(o.whiteness.outside, 5);
  EXPECT_NE(FormatResiduals("residuals", r).find("y1: not white"), std::string::npos);
}

TEST(Residuals, DependenceOnADelayedInputPeaksAtThatLag) {
  Rng rng(5);
  std::vector<ResidualSegment> segments(2);
  for (auto& s : segments) {
    const int n = 1500;
    s.u.resize(n, 2);
    s.e.resize(n, 1);
    for (int t = 0; t < n; ++t) {
      s.u(t, 0) = rng.Normal();
      s.u(t, 1) = rng.Normal();
      s.e(t, 0) = rng.Normal() + (t >= 3 ? 0.5 * s.u(t - 3, 1) : 0.0);
    }
  }
  const ResidualAnalysis r = AnalyseResiduals(segments, Channels("u", 2), Channels("e", 1));
  const OutputResiduals& o = r.outputs[0];
  const int m = r.max_tau;
  EXPECT_FALSE(o.independent_of_inputs);
  EXPECT_EQ(o.input_dependence_input, 1);
  EXPECT_EQ(o.input_dependence.max_abs_tau, 3);
  const CrossCorrelation& c = o.cross[1];
  EXPECT_EQ(c.summary.max_abs_tau, 3);
  EXPECT_GT(c.r(3 + m), r.bound_99);
  // e = w + 0.5 u(t-3) with unit variances: r_ue(3) = 0.5 / sqrt(1.25).
  EXPECT_NEAR(c.r(3 + m), 0.5 / std::sqrt(1.25), 0.05);
  // Positive tau is "input leads": the mirrored lag shows nothing.
  EXPECT_LT(std::abs(c.r(-3 + m)), r.bound_99);
}

TEST(Residuals, ZeroVarianceIsReportedAsZeroWithoutNaN) {
  std::vector<ResidualSegment> segments(1);
  ResidualSegment& s = segments[0];
  s.e = Eigen::MatrixXd::Zero(100, 2);
  s.e.col(0).setConstant(2.0);  // a biased but constant residual
  s.u.resize(100, 2);
  s.u.col(0).setConstant(1.0);  // a constant input
  Rng rng(6);
  for (int t = 0; t < 100; ++t) s.u(t, 1) = rng.Normal();
  for (int t = 0; t < 100; ++t) s.e(t, 1) = rng.Normal();  // a normal residual
  const ResidualAnalysis r = AnalyseResiduals(segments, Channels("u", 2), Channels("e", 2));

  const OutputResiduals& constant = r.outputs[0];
  EXPECT_TRUE(constant.residual_zero_variance);
  EXPECT_EQ(constant.residual_std, 0.0);
  EXPECT_TRUE(constant.autocorrelation.isZero(0.0));
  for (const auto& c : constant.cross) EXPECT_TRUE(c.r.isZero(0.0));
  EXPECT_FALSE(constant.white);  // no verdict
  EXPECT_FALSE(constant.independent_of_inputs);

  const OutputResiduals& normal = r.outputs[1];
  EXPECT_FALSE(normal.residual_zero_variance);
  EXPECT_NEAR(normal.autocorrelation(0), 1.0, 1e-12);
  EXPECT_TRUE(normal.cross[0].input_zero_variance);
  EXPECT_TRUE(normal.cross[0].r.isZero(0.0));
  EXPECT_FALSE(normal.cross[1].input_zero_variance);
  for (const auto& o : r.outputs) {
    EXPECT_TRUE(o.autocorrelation.allFinite());
    for (const auto& c : o.cross) EXPECT_TRUE(c.r.allFinite());
  }

  const nlohmann::json j = ResidualsToJson(r);
  EXPECT_TRUE(j["outputs"][0]["white"].is_null());
  EXPECT_TRUE(j["outputs"][0]["independent_of_inputs"].is_null());
  EXPECT_TRUE(j["outputs"][0]["residual_zero_variance"].get<bool>());
  EXPECT_TRUE(j["outputs"][1]["white"].is_boolean());
  EXPECT_TRUE(j["outputs"][1]["cross_correlation"][0]["input_zero_variance"].get<bool>());
  EXPECT_EQ(j.dump().find("NaN"), std::string::npos);
  EXPECT_NE(FormatResiduals("residuals", r).find("zero variance"), std::string::npos);
}

TEST(Residuals, ExactlyZeroResidualOfAPerfectModelHasZeroVariance) {
  // Noise-free data of the model itself: every residual is exactly 0.
  const ResidualAnalysis r = AnalyseResiduals(
      StaticGainModel(), test::MakeDataset(
                             1, 200, 1, 1, 7, 1.0,
                             [](const Eigen::MatrixXd& u, const Eigen::MatrixXd&, Eigen::Index t) {
                               return Eigen::VectorXd::Constant(1, 0.5 * u(t - 1, 0));
                             },
                             1));
  EXPECT_TRUE(r.outputs[0].residual_zero_variance);
  EXPECT_TRUE(r.outputs[0].autocorrelation.allFinite());
}

TEST(Residuals, SumsStopAtExperimentBoundaries) {
  // e = u = [1 2] and [3 4]: pooled mean 2.5, deviations [-1.5 -0.5] [0.5 1.5],
  // R(0) = 5/4, R(1) = ((-0.5)(-1.5) + (1.5)(0.5)) / 4 = 3/8 -> r(1) = 0.3.
  // Across the boundary the pair (0.5)(-0.5) would make it 0.1.
  std::vector<ResidualSegment> segments(2);
  segments[0].e = Eigen::Vector2d(1, 2);
  segments[1].e = Eigen::Vector2d(3, 4);
  for (auto& s : segments) s.u = s.e;
  const ResidualAnalysis r = AnalyseResiduals(segments, Channels("u", 1), Channels("e", 1), 1);
  const OutputResiduals& o = r.outputs[0];
  EXPECT_EQ(r.samples, 4);
  EXPECT_NEAR(o.residual_mean, 2.5, 1e-15);
  EXPECT_NEAR(o.residual_std, std::sqrt(1.25), 1e-15);
  EXPECT_NEAR(o.autocorrelation(1), 0.3, 1e-15);
  // r_ue(tau) at index tau + 1: u = e, so r_ue(0) = 1 and r_ue(+-1) = r_ee(1).
  EXPECT_NEAR(o.cross[0].r(0), 0.3, 1e-15);
  EXPECT_NEAR(o.cross[0].r(1), 1.0, 1e-15);
  EXPECT_NEAR(o.cross[0].r(2), 0.3, 1e-15);
}

TEST(Residuals, BadInputIsAnInputError) {
  std::vector<ResidualSegment> segments(1);
  segments[0].e = Eigen::Vector2d(1, 2);
  segments[0].u = Eigen::Vector2d(1, 2);
  EXPECT_THROW(AnalyseResiduals(segments, Channels("u", 1), Channels("e", 1), 0), InputError);
  EXPECT_THROW(AnalyseResiduals({}, Channels("u", 1), Channels("e", 1)), InputError);
  // Two inputs in the data, one in the model.
  const Dataset two_inputs = test::MakeDataset(
      1, 50, 2, 1, 8, 1.0, [](const Eigen::MatrixXd&, const Eigen::MatrixXd&, Eigen::Index) {
        return Eigen::VectorXd::Zero(1);
      });
  EXPECT_THROW(AnalyseResiduals(StaticGainModel(), two_inputs), InputError);
}

}  // namespace
}  // namespace ugv
