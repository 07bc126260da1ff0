// The divergence guard, the output saturation, internal scaling (results
// invariant to the data's units) and the multiple-shooting refinement.

#include <gtest/gtest.h>

#include <cmath>

#include "sysid/sysid_test_util.h"
#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/refine.h"
#include "ugv/sysid/narx/scaling.h"

namespace ugv {
namespace {

// y(t) = 0.8 y(t-1) + 0.5 u(t-1): stable, first order.
Dataset FirstOrder(int n = 600, int experiments = 2) {
  return test::MakeDataset(experiments, n, 1, 1, 21, 1.0,
                           [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
                             Eigen::VectorXd v(1);
                             v[0] = 0.8 * y(t - 1, 0) + 0.5 * u(t - 1, 0);
                             return v;
                           });
}

/// y(t) = a y(t-1) + b u(t-1) on raw regressors.
NarxModel LinearModel(const Dataset& d, double a, double b) {
  std::vector<std::unique_ptr<Nonlinearity>> maps;
  maps.push_back(
      std::make_unique<LinearMap>(RegressorProjection::Identity(2), false, Eigen::Vector2d(a, b)));
  return NarxModel(ModelStructure::kNarx, d.sample_time_s(), d.inputs(), d.outputs(),
                   NarxOrders::Uniform(1, 1, 1, 1, 1), std::move(maps));
}

TEST(DivergenceGuard, AnUnstableCandidateIsFlaggedAndStopped) {
  const Dataset d = FirstOrder();
  NarxModel unstable = LinearModel(d, 1.5, 0.5);  // pole at 1.5
  unstable.set_envelope(OutputEnvelope::Around(d));
  EXPECT_FALSE(BoundedFreeRun(unstable, d)[0]);
  const DatasetMetrics m = EvaluateModel(unstable, d);
  EXPECT_FALSE(m.outputs[0].stable_free_run);
  EXPECT_EQ(DivergedOutputs(m).size(), 1u);
  // The stopping simulation ends at the first sample outside the envelope.
  bool diverged = false;
  const auto& e = d.experiments()[0];
  const Eigen::MatrixXd y = unstable.Simulate(e.u, e.y.topRows(1), &unstable.envelope(), &diverged);
  EXPECT_TRUE(diverged);
  EXPECT_TRUE(std::isnan(y(y.rows() - 1, 0)));
  EXPECT_TRUE(std::isinf(FreeRunError(unstable, d, {0}, unstable.envelope())));
  // The true model stays bounded.
  NarxModel truth = LinearModel(d, 0.8, 0.5);
  truth.set_envelope(OutputEnvelope::Around(d));
  EXPECT_TRUE(BoundedFreeRun(truth, d)[0]);
  EXPECT_TRUE(EvaluateModel(truth, d).outputs[0].stable_free_run);
}

TEST(DivergenceGuard, SimulationRefinementLeavesAnUnstableStart) {
  // Started at the unstable a = 1.5 (its free run diverges: infinite score),
  // the windowed search reaches the stable truth; the model keeps only
  // iterates whose free run is bounded.
  const Dataset d = FirstOrder();
  NarxModel m = LinearModel(d, 1.5, 0.2);
  SimulationRefineOptions o;
  o.lm.max_iterations = 50;
  o.windows = {8, 0};
  o.envelope = OutputEnvelope::Around(d);
  RefineSimulation(m, d, {0}, o);
  // Noise-free data; the search stops on Ceres' relative cost tolerance.
  EXPECT_NEAR(m.map(0).parameters()[0], 0.8, 1e-3);
  EXPECT_NEAR(m.map(0).parameters()[1], 0.5, 1e-3);
  EXPECT_TRUE(std::isfinite(FreeRunError(m, d, {0}, o.envelope)));
}

TEST(MultipleShooting, WindowsAndWholeExperimentsReachTheSameOptimum) {
  const Dataset d = FirstOrder(3000, 1);
  for (std::vector<int> windows :
       {std::vector<int>{50}, std::vector<int>{0}, DefaultWindowSchedule(d, 1)}) {
    NarxModel m = LinearModel(d, 0.3, 0.1);
    SimulationRefineOptions o;
    o.lm.max_iterations = 40;
    o.windows = windows;
    o.envelope = OutputEnvelope::Around(d);
    RefineSimulation(m, d, {0}, o);
    EXPECT_NEAR(m.map(0).parameters()[0], 0.8, 1e-3) << windows.size();
    EXPECT_NEAR(m.map(0).parameters()[1], 0.5, 1e-3) << windows.size();
  }
  // 256 (or 4 max_lag), x4 per stage below half the longest record, then whole records.
  EXPECT_EQ(DefaultWindowSchedule(d, 1), (std::vector<int>{256, 1024, 0}));
  EXPECT_EQ(DefaultWindowSchedule(d, 100), (std::vector<int>{400, 0}));
}

TEST(OutputLimits, SaturateTheFreeRunAndRoundTrip) {
  const Dataset d = FirstOrder();
  NarxModel m = LinearModel(d, 1.5, 0.5);
  m.set_limits({Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 2.0)});
  const auto& e = d.experiments()[0];
  const Eigen::MatrixXd y = m.Simulate(e.u, e.y.topRows(1));
  EXPECT_LE(y.col(0).tail(y.rows() - 1).maxCoeff(), 2.0);
  EXPECT_GE(y.col(0).tail(y.rows() - 1).minCoeff(), -1.0);
  EXPECT_TRUE(std::isnan(m.limits().Apply(0, std::nan(""))));  // a broken map stays visible
  const std::string path = ugv::test::TempPath("limits_model.json");
  SaveModel(path, m);
  const NarxModel back = LoadModel(path);
  ASSERT_FALSE(back.limits().empty());
  EXPECT_EQ(back.limits().hi[0], 2.0);
  EXPECT_EQ(back.limits().lo[0], -1.0);
}

TEST(OutputLimits, IdentifiedModelsSaturateAtTheEstimationRange) {
  const Dataset d = FirstOrder();
  const NarxModel arx = FitArx(d, NarxOrders::Uniform(1, 1, 1, 1, 1));
  ASSERT_FALSE(arx.limits().empty());
  const OutputLimits range = OutputLimits::RangeOf(d);
  EXPECT_NEAR(arx.limits().lo[0], range.lo[0], 1e-12);
  EXPECT_NEAR(arx.limits().hi[0], range.hi[0], 1e-12);
  ArxOptions off;
  off.output_limits = false;
  EXPECT_TRUE(FitArx(d, NarxOrders::Uniform(1, 1, 1, 1, 1), off).limits().empty());
}

// A nonlinear system whose output sits far from zero, in volts.
Dataset Volts() {
  return test::MakeDataset(
      2, 500, 1, 1, 31, 1.0,
      [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        Eigen::VectorXd v(1);
        const double yp = y(t - 1, 0) - 5.0;
        v[0] = 5.0 + 0.7 * yp + std::tanh(2.0 * u(t - 1, 0)) + 0.3 * std::tanh(yp) * std::tanh(yp);
        return v;
      },
      1);
}

Dataset ToMillivolts(const Dataset& d) {
  Dataset out(d.sample_time_s(), d.inputs(), d.outputs());
  for (Experiment e : d.experiments()) {
    e.u *= 1000.0;
    e.y *= 1000.0;
    out.Add(std::move(e));
  }
  return out;
}

TEST(Scaling, FitsAreInvariantToTheUnitsOfTheData) {
  // The same data in volts and in millivolts give the same model, in its
  // units: every simulated sample of the mV model is 1000 times the V model's.
  const Dataset v = Volts(), mv = ToMillivolts(v);
  const NarxOrders orders = NarxOrders::Uniform(1, 1, 1, 1, 1);
  for (NonlinearityType t :
       {NonlinearityType::kSigmoidnet, NonlinearityType::kWavenet, NonlinearityType::kPolynomial}) {
    NarxFitOptions o;
    o.nonlinearity = t;
    o.units = {4};
    o.max_iterations = 10;
    o.threads = 1;
    const NarxModel a = FitNarx(v, orders, o), b = FitNarx(mv, orders, o);
    const auto& e = v.experiments()[1];
    const auto& em = mv.experiments()[1];
    const Eigen::MatrixXd ya = a.Simulate(e.u, e.y.topRows(1));
    const Eigen::MatrixXd yb = b.Simulate(em.u, em.y.topRows(1));
    EXPECT_LT((1000.0 * ya - yb).cwiseAbs().maxCoeff(), 1e-6 * yb.cwiseAbs().maxCoeff())
        << ToString(t);
    EXPECT_NEAR(EvaluateModel(a, v).outputs[0].fit_simulation_pct,
                EvaluateModel(b, mv).outputs[0].fit_simulation_pct, 1e-6)
        << ToString(t);
  }
  const NarxModel a = FitArx(v, orders), b = FitArx(mv, orders);
  EXPECT_NEAR(EvaluateModel(a, v).outputs[0].fit_simulation_pct,
              EvaluateModel(b, mv).outputs[0].fit_simulation_pct, 1e-9);
}

TEST(Scaling, ChannelsTooLargeToScaleAreAnInputError) {
  Dataset d = FirstOrder();
  d.mutable_experiments()[0].y(5, 0) = 1e308;
  try {
    ChannelScaling::Estimate(d, true);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("output 'y1'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ugv
