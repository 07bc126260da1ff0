#include "ugv/sysid/metrics/metrics.h"

#include <gtest/gtest.h>

namespace ugv {
namespace {

TEST(Metrics, FitPercentMatchesHandComputedValue) {
  const Eigen::Vector4d y(1, 2, 3, 4), yhat(1, 2, 3, 5);
  // |y - yhat| = 1; |y - mean| = sqrt(2.25 + 0.25 + 0.25 + 2.25) = sqrt(5).
  EXPECT_NEAR(FitPercent(y, yhat), 100.0 * (1.0 - 1.0 / std::sqrt(5.0)), 1e-12);
  EXPECT_NEAR(Nrmse(y, yhat), 1.0 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(Rmse(y, yhat), 0.5, 1e-12);
}

TEST(Metrics, PredictingTheMeanGivesZeroFit) {
  const Eigen::Vector3d y(1, 2, 6);
  EXPECT_NEAR(FitPercent(y, Eigen::Vector3d::Constant(3.0)), 0.0, 1e-12);
}

TEST(Metrics, FpeMatchesHandComputedValue) {
  Eigen::MatrixXd e(4, 2);
  e << 1, 0, 0, 1, -1, 0, 0, -1;  // E'E/N = diag(0.5, 0.5), det 0.25
  EXPECT_NEAR(Fpe(e, 1), 0.25 * (1 + 0.25) / (1 - 0.25), 1e-12);
  EXPECT_TRUE(std::isinf(Fpe(e, 4)));
}

}  // namespace
}  // namespace ugv
