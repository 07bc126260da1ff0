#include <gtest/gtest.h>

#include "sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/sysid/fit.h"
#include "ugv/sysid/metrics.h"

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
  const NarxModel m = FitArx(MimoArxData(), MimoOrders());
  // Regressor order: y1(t-1), y2(t-1), u1(t-1), u2(t).
  const Eigen::Vector4d theta1(0.6, -0.1, 0.5, 0.2), theta2(0.05, 0.7, -0.3, 0.8);
  EXPECT_LT((m.map(0).parameters() - theta1).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((m.map(1).parameters() - theta2).cwiseAbs().maxCoeff(), 1e-9);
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
