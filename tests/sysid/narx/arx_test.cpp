#include <gtest/gtest.h>

#include "sysid/sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/narx/fit.h"

namespace ugv {
namespace {

// y1(t) = 0.6 y1(t-1) - 0.1 y2(t-1) + 0.5 u1(t-1) + 0.2 u2(t)
// y2(t) = 0.05 y1(t-1) + 0.7 y2(t-1) - 0.3 u1(t-1) + 0.8 u2(t)
Dataset MimoArxData() {
  return test::MakeDataset(
      3, 300, 2, 2, 7, 1.0,
      [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        return Eigen::Vector2d(
            0.6 * y(t - 1, 0) - 0.1 * y(t - 1, 1) + 0.5 * u(t - 1, 0) + 0.2 * u(t, 1),
            0.05 * y(t - 1, 0) + 0.7 * y(t - 1, 1) - 0.3 * u(t - 1, 0) + 0.8 * u(t, 1));
      },
      1);
}

NarxOrders MimoOrders() {
  NarxOrders o = NarxOrders::Uniform(2, 2, 1, 1, 1);
  o.nk(0, 1) = 0;
  o.nk(1, 1) = 0;
  return o;
}

TEST(Arx, RecoversKnownMimoCoefficientsFromNoiseFreeData) {
  // Regressor order: y1(t-1), y2(t-1), u1(t-1), u2(t).
  const Eigen::Vector4d theta1(0.6, -0.1, 0.5, 0.2), theta2(0.05, 0.7, -0.3, 0.8);
  const NarxModel plain = FitArx(MimoArxData(), MimoOrders(), ArxOptions{false, true});
  EXPECT_LT((plain.map(0).parameters() - theta1).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((plain.map(1).parameters() - theta2).cwiseAbs().maxCoeff(), 1e-9);
  // With the (default) intercept: the same coefficients after it, the intercept 0.
  const NarxModel m = FitArx(MimoArxData(), MimoOrders());
  for (int i = 0; i < 2; ++i) {
    const Eigen::VectorXd& p = m.map(i).parameters();
    ASSERT_EQ(p.size(), 5);
    EXPECT_NEAR(p[0], 0.0, 1e-9);
    EXPECT_LT((p.tail(4) - (i == 0 ? theta1 : theta2)).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Arx, InterceptRecoversAnOperatingPointFarFromZero) {
  // y(t) = 0.8 y(t-1) + 0.5 u(t-1) + 20: an output resting near 100, as a
  // speed signal with an offset (ARX without an intercept cannot fit it).
  Rng rng(7);
  Dataset d(1.0, {{"u", ""}}, {{"y", ""}});
  Experiment e;
  e.name = "e";
  e.u.resize(400, 1);
  e.y.resize(400, 1);
  e.y(0, 0) = 100.0;
  for (int t = 0; t < 400; ++t) e.u(t, 0) = rng.Normal();
  for (int t = 1; t < 400; ++t) e.y(t, 0) = 0.8 * e.y(t - 1, 0) + 0.5 * e.u(t - 1, 0) + 20.0;
  d.Add(e);
  const NarxModel m = FitArx(d, NarxOrders::Uniform(1, 1, 1, 1, 1));
  EXPECT_NEAR(m.map(0).parameters()[0], 20.0, 1e-8);
  EXPECT_NEAR(m.map(0).parameters()[1], 0.8, 1e-10);
  EXPECT_NEAR(m.map(0).parameters()[2], 0.5, 1e-10);
  const NarxModel plain = FitArx(d, NarxOrders::Uniform(1, 1, 1, 1, 1), ArxOptions{false, true});
  EXPECT_GT(EvaluateModel(m, d).outputs[0].fit_simulation_pct, 99.999);
  EXPECT_LT(EvaluateModel(plain, d).outputs[0].fit_simulation_pct,
            EvaluateModel(m, d).outputs[0].fit_simulation_pct);
}

TEST(Arx, FreeRunOfTheTrueModelFitsPerfectly) {
  const Dataset d = MimoArxData();
  const DatasetMetrics metrics = EvaluateModel(FitArx(d, MimoOrders()), d);
  for (const auto& o : metrics.outputs)
    EXPECT_GT(o.fit_simulation_pct, 100.0 - 1e-6);  // noise-free: exact
}

TEST(Arx, SingularProblemIsAnInputError) {
  // u2 is a copy of u1: the regressors u1(t-1) and u2(t-1) are collinear.
  Dataset d = MimoArxData();
  for (auto& e : d.mutable_experiments()) e.u.col(1) = e.u.col(0);
  try {
    FitArx(d, NarxOrders::Uniform(2, 2, 1, 1, 1));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("singular"), std::string::npos) << e.what();
  }
}

TEST(Arx, TooFewSamplesIsAnInputError) {
  const Dataset d = MimoArxData().Trim(0, 4);
  try {
    FitArx(d, NarxOrders::Uniform(2, 2, 2, 2, 1));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("too few samples"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ugv
