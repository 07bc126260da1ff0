#include "ugv/sysid/narx/regressors.h"

#include <gtest/gtest.h>

#include "ugv/core/error.h"

namespace ugv {
namespace {

// One experiment with u = [10 20 ...], [100 200 ...] and y = [1 2 ...], [-1 -2 ...].
Dataset SmallData(int experiments, int n) {
  Dataset d(0.1, {{"uL", ""}, {"uR", ""}}, {{"yL", ""}, {"yR", ""}});
  for (int e = 0; e < experiments; ++e) {
    Experiment x{"e", Eigen::MatrixXd(n, 2), Eigen::MatrixXd(n, 2), 0.0, ""};
    for (int t = 0; t < n; ++t) {
      const double base = 1000.0 * e + t + 1;
      x.u.row(t) << 10.0 * base, 100.0 * base;
      x.y.row(t) << base, -base;
    }
    d.Add(x);
  }
  return d;
}

TEST(Regressors, ThesisPresetMatchesHandBuiltMatrix) {
  const RegressorLayout layout(NarxOrders::ThesisPreset());
  ASSERT_EQ(layout.max_lag(), 2);
  const RegressionData left = BuildRegressors(SmallData(1, 5), layout, 0);
  // Output 1: yL(t-1), uL(t-1), uL(t-2), uR(t), uR(t-1); rows t = 2, 3, 4 (values t+1).
  Eigen::MatrixXd expected(3, 5);
  expected << 2, 20, 10, 300, 200,  //
      3, 30, 20, 400, 300,          //
      4, 40, 30, 500, 400;
  EXPECT_EQ(left.X, expected);
  EXPECT_EQ(left.y, Eigen::Vector3d(3, 4, 5));
  // Output 2: yR(t-1), uL(t), uL(t-1), uR(t-1), uR(t-2).
  const RegressionData right = BuildRegressors(SmallData(1, 5), layout, 1);
  Eigen::MatrixXd expected_r(3, 5);
  expected_r << -2, 30, 20, 200, 100,  //
      -3, 40, 30, 300, 200,            //
      -4, 50, 40, 400, 300;
  EXPECT_EQ(right.X, expected_r);
}

TEST(Regressors, NkZeroIsDirectFeedthrough) {
  const RegressorLayout layout(NarxOrders::Uniform(2, 2, 0, 1, 0));
  EXPECT_EQ(layout.max_lag(), 0);
  const RegressionData d = BuildRegressors(SmallData(1, 3), layout, 0);
  ASSERT_EQ(d.X.rows(), 3);
  EXPECT_EQ(d.X.row(1), Eigen::RowVector2d(20, 200));  // u at the same sample
}

TEST(Regressors, NeverReachAcrossExperimentBoundaries) {
  const RegressorLayout layout(NarxOrders::ThesisPreset());
  const RegressionData d = BuildRegressors(SmallData(2, 4), layout, 0);
  ASSERT_EQ(d.X.rows(), 4);  // 2 usable rows per experiment
  // The first row of experiment 2 uses only experiment-2 samples (values >= 1001).
  EXPECT_GE(d.X.row(2).minCoeff(), 1001.0);
  EXPECT_EQ(d.X(2, 0), 1002.0);
  EXPECT_EQ(d.y(2), 1003.0);
}

TEST(Regressors, ShortExperimentsContributeNothing) {
  const RegressorLayout layout(NarxOrders::ThesisPreset());
  EXPECT_EQ(BuildRegressors(SmallData(1, 2), layout, 0).X.rows(), 0);
}

TEST(Regressors, NamesFollowMatlabOrder) {
  const RegressorLayout layout(NarxOrders::ThesisPreset());
  const auto names = layout.Names(0, {{"uL", ""}, {"uR", ""}}, {{"yL", ""}, {"yR", ""}});
  EXPECT_EQ(names, (std::vector<std::string>{"yL(t-1)", "uL(t-1)", "uL(t-2)", "uR(t)", "uR(t-1)"}));
}

TEST(Regressors, BadOrdersAreRejectedWithTheirName) {
  NarxOrders o = NarxOrders::ThesisPreset();
  o.nb(0, 1) = -1;
  try {
    ValidateOrders(o, 2, 2);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nb"), std::string::npos);
  }
  EXPECT_THROW(ValidateOrders(NarxOrders::Uniform(2, 1, 1, 1, 1), 2, 2), InputError);  // wrong size
  EXPECT_THROW(ValidateOrders(NarxOrders::Uniform(2, 2, 0, 0, 1), 2, 2),
               InputError);  // no regressor
  EXPECT_THROW(ParseOrderMatrix({1, 2, 3}, 2, 2, "--na"), InputError);
  EXPECT_EQ(ParseOrderMatrix({1, 0, 0, 1}, 2, 2, "--na"), Eigen::Matrix2i::Identity());
}

}  // namespace
}  // namespace ugv
