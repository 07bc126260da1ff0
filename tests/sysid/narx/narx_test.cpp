#include <gtest/gtest.h>

#include <cmath>

#include "sysid/sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/order_selection.h"

namespace ugv {
namespace {

// A saturating first-order system with a state-dependent gain:
// y(t) = 0.6 y(t-1) + tanh(1.5 u(t-1)) (1 - 0.1 y(t-1)^2 / (1 + y(t-1)^2)).
Eigen::VectorXd Step(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
  const double yp = y(t - 1, 0);
  return Eigen::VectorXd::Constant(
      1, 0.6 * yp + std::tanh(1.5 * u(t - 1, 0)) * (1.0 - 0.1 * yp * yp / (1.0 + yp * yp)));
}

Dataset NonlinearData(std::uint64_t seed) {
  return test::MakeDataset(2, 500, 1, 1, seed, 1.5, Step, 1);
}

NarxFitOptions Options(NonlinearityType type, int units) {
  NarxFitOptions o;
  o.nonlinearity = type;
  o.units = {units};
  o.max_iterations = 20;
  o.seed = 3;
  return o;
}

TEST(Narx, WavenetFitsAKnownNonlinearSystemOnFreshData) {
  const NarxModel m = FitNarx(NonlinearData(1), NarxOrders::Uniform(1, 1, 1, 1, 1),
                              Options(NonlinearityType::kWavenet, 20));
  const DatasetMetrics fresh = EvaluateModel(m, NonlinearData(2));
  EXPECT_GE(fresh.outputs[0].fit_prediction_pct, 99.0);
  EXPECT_GE(fresh.outputs[0].fit_simulation_pct, 98.5);  // 98.95 measured
}

TEST(Narx, SigmoidnetFitsAKnownNonlinearSystemOnFreshData) {
  const NarxModel m = FitNarx(NonlinearData(1), NarxOrders::Uniform(1, 1, 1, 1, 1),
                              Options(NonlinearityType::kSigmoidnet, 10));
  EXPECT_GE(EvaluateModel(m, NonlinearData(2)).outputs[0].fit_simulation_pct, 99.0);
}

TEST(Narx, NonlinearModelBeatsLinearOnANonlinearSystem) {
  const Dataset d = NonlinearData(1);
  const NarxOrders o = NarxOrders::Uniform(1, 1, 1, 1, 1);
  const double lin =
      EvaluateModel(FitNarx(d, o, Options(NonlinearityType::kLinear, 0)), NonlinearData(2))
          .outputs[0]
          .fit_simulation_pct;
  const double wav =
      EvaluateModel(FitNarx(d, o, Options(NonlinearityType::kWavenet, 20)), NonlinearData(2))
          .outputs[0]
          .fit_simulation_pct;
  EXPECT_GT(wav, lin + 5.0);
}

TEST(Narx, RefinementDoesNotIncreaseTheEstimationError) {
  const Dataset d = NonlinearData(1);
  const NarxOrders o = NarxOrders::Uniform(1, 1, 1, 1, 1);
  NarxFitOptions init = Options(NonlinearityType::kWavenet, 8);
  init.max_iterations = 0;
  const double before = EvaluateModel(FitNarx(d, o, init), d).outputs[0].rmse_prediction;
  const double after = EvaluateModel(FitNarx(d, o, Options(NonlinearityType::kWavenet, 8)), d)
                           .outputs[0]
                           .rmse_prediction;
  EXPECT_LE(after, before * (1.0 + 1e-12));
}

TEST(Narx, SimulationFocusDoesNotWorsenTheFreeRunError) {
  const Dataset d = NonlinearData(1);
  const NarxOrders o = NarxOrders::Uniform(1, 1, 1, 1, 1);
  NarxFitOptions sim = Options(NonlinearityType::kSigmoidnet, 6);
  sim.focus = Focus::kSimulation;
  const double pred_focus =
      EvaluateModel(FitNarx(d, o, Options(NonlinearityType::kSigmoidnet, 6)), d)
          .outputs[0]
          .rmse_simulation;
  const double sim_focus = EvaluateModel(FitNarx(d, o, sim), d).outputs[0].rmse_simulation;
  EXPECT_LE(sim_focus, pred_focus * (1.0 + 1e-9));
}

TEST(Narx, SameSeedGivesTheSameModel) {
  const Dataset d = NonlinearData(1);
  const NarxOrders o = NarxOrders::Uniform(1, 1, 1, 2, 1);
  const auto a = ModelToJson(FitNarx(d, o, Options(NonlinearityType::kSigmoidnet, 5)));
  const auto b = ModelToJson(FitNarx(d, o, Options(NonlinearityType::kSigmoidnet, 5)));
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(Narx, UnitCountIsChosenOnEstimationDataWhenNotGiven) {
  NarxFitOptions o = Options(NonlinearityType::kWavenet, 0);
  o.units.clear();
  o.max_units = 20;
  o.max_iterations = 0;
  FitSummary s;
  FitNarx(NonlinearData(1), NarxOrders::Uniform(1, 1, 1, 1, 1), o, &s);
  ASSERT_EQ(s.units.size(), 1u);
  EXPECT_GT(s.units[0], 0);  // a nonlinear system needs units
  EXPECT_LE(s.units[0], 20);
}

TEST(Narx, OrderSelectionFindsTheTrueOrdersOfAnArxSystem) {
  // y(t) = 1.2 y(t-1) - 0.5 y(t-2) + u(t-1) + 0.4 u(t-2): na = 2, nb = 2, nk = 1.
  const Dataset d = test::MakeDataset(
      2, 400, 1, 1, 5, 1.0, [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        return Eigen::VectorXd::Constant(
            1, 1.2 * y(t - 1, 0) - 0.5 * y(t - 2, 0) + u(t - 1, 0) + 0.4 * u(t - 2, 0));
      });
  OrderSearch search;
  search.nk = Eigen::MatrixXi::Constant(1, 1, 1);
  const NarxOrders o = SelectOrders(d, ModelStructure::kArx, NarxFitOptions{}, search);
  EXPECT_GE(o.na(0, 0), 2);
  EXPECT_GE(o.nb(0, 0), 2);
}

TEST(Narx, InterruptBeforeStartKeepsAUsableModel) {
  std::atomic<bool> stop{true};
  NarxFitOptions o = Options(NonlinearityType::kWavenet, 10);
  o.interrupt = &stop;
  FitSummary s;
  const NarxModel m = FitNarx(NonlinearData(1), NarxOrders::Uniform(1, 1, 1, 1, 1), o, &s);
  EXPECT_TRUE(s.interrupted);
  EXPECT_TRUE(std::isfinite(EvaluateModel(m, NonlinearData(2)).outputs[0].fit_prediction_pct));
}

TEST(Narx, TooFewSamplesForTheUnitsIsAnInputError) {
  EXPECT_THROW(FitNarx(NonlinearData(1).Trim(0, 20), NarxOrders::Uniform(1, 1, 1, 1, 1),
                       Options(NonlinearityType::kWavenet, 50)),
               InputError);
}

}  // namespace
}  // namespace ugv
