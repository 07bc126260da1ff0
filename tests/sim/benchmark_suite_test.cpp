// The benchmark protocol (benchmark_suite.h): the metrics, the initial
// samples left out, median and best over seeds, refusals by name.

#include "ugv/sim/benchmark_suite.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"

namespace ugv {
namespace {

TEST(BenchmarkMetric, RmseAndRrseOverTheScoredSamplesOfEveryExperiment) {
  Eigen::MatrixXd y(4, 1), yhat(4, 1);
  y << 100, 1, 2, 3;  // the first sample is the initial condition
  yhat << 0, 1, 2, 5;
  EXPECT_NEAR(BenchmarkMetric("rmse", {y}, {yhat}, 1), std::sqrt(4.0 / 3.0), 1e-12);
  // RRSE: |y - yhat| / |y - mean(y)| over samples 1..3 (mean 2): 2 / sqrt(2).
  EXPECT_NEAR(BenchmarkMetric("rrse", {y}, {yhat}, 1), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(BenchmarkMetric("rmse", {y, y}, {yhat, yhat}, 1), std::sqrt(4.0 / 3.0), 1e-12);
  EXPECT_TRUE(std::isnan(BenchmarkMetric("rmse", {y}, {yhat}, 4)));
}

/// A first-order system y(t) = 0.9 y(t-1) + 0.5 u(t-1) + noise.
RoleSplit Lag(std::uint64_t seed) {
  Rng rng(seed);
  RoleSplit s;
  for (Dataset* d : {&s.estimation, &s.validation}) {
    *d = Dataset(1.0, {{"u", ""}}, {{"y", ""}});
    Experiment e{"e", Eigen::MatrixXd(300, 1), Eigen::MatrixXd::Zero(300, 1), 0, ""};
    for (Eigen::Index t = 0; t < 300; ++t) e.u(t, 0) = t % 20 < 10 ? 1.0 : -1.0;
    for (Eigen::Index t = 1; t < 300; ++t)
      e.y(t, 0) = 0.9 * e.y(t - 1, 0) + 0.5 * e.u(t - 1, 0) + 0.01 * rng.Normal();
    d->Add(std::move(e));
  }
  return s;
}

BenchmarkCase LagCase() {
  return {"lag", "rmse", "V", 3, "test", [] { return Lag(3); }, {{"paper", 0.5, "someone"}}};
}

TEST(RunBenchmarks, MedianAndBestOverSeedsBesideTheReference) {
  BenchmarkRequest q;
  q.family = "ss";
  q.options = {{"epochs", "3"}, {"hidden", "3"}, {"encoder-hidden", "3"}, {"ss-starts", "1"}};
  q.seeds = 3;
  const std::vector<BenchmarkRun> runs = RunBenchmarks(q, {LagCase()});
  ASSERT_EQ(runs.size(), 1u);
  const BenchmarkRun& r = runs[0];
  ASSERT_EQ(r.values.size(), 3u);
  EXPECT_NE(r.values[0], r.values[1]);  // the seed changes the neural model
  EXPECT_LE(r.best, r.median);
  EXPECT_EQ(r.best, *std::min_element(r.values.begin(), r.values.end()));
  EXPECT_LT(r.arx, 0.05);  // least squares recovers the lag to the noise
  EXPECT_EQ(r.init_window, 3);
  const nlohmann::json j = BenchmarksJson(runs);
  EXPECT_EQ(j[0]["case"], "lag");
  EXPECT_EQ(j[0]["published"][0]["value"], 0.5);
  EXPECT_NE(FormatBenchmarks(runs).find("published: paper"), std::string::npos);
}

TEST(RunBenchmarks, UnknownCasesAndGivenSeedsAreRefusedByName) {
  BenchmarkRequest q;
  q.option_prefix = "--";
  q.cases = {"lag", "tanks"};
  try {
    RunBenchmarks(q, {LagCase()});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'tanks'"), std::string::npos) << e.what();
  }
  q.cases = {};
  q.options = {{"seed", "2"}};
  EXPECT_THROW(RunBenchmarks(q, {LagCase()}), InputError);
  q.options = {{"units", "-3"}};
  EXPECT_THROW(RunBenchmarks(q, {LagCase()}), InputError);
}

}  // namespace
}  // namespace ugv
