#include "ugv/sysid/model_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sysid_test_util.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/narx/fit.h"

namespace ugv {
namespace {

Dataset TwoByTwo() {
  return test::MakeDataset(2, 300, 2, 2, 21, 1.0,
                           [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
                             return Eigen::Vector2d(
                                 0.5 * y(t - 1, 0) + std::tanh(u(t - 1, 0) + 0.3 * u(t, 1)),
                                 0.4 * y(t - 1, 1) + std::tanh(u(t - 1, 1) - 0.2 * u(t, 0)));
                           });
}

NarxModel Fit(NonlinearityType type, const NarxOrders& o) {
  NarxFitOptions opt;
  opt.nonlinearity = type;
  opt.units = {6};
  opt.max_iterations = 3;
  return FitNarx(TwoByTwo(), o, opt);
}

// ctest runs the tests of this binary as parallel processes: one name per process.
std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("ugv_sysid_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

class RoundTrip : public ::testing::TestWithParam<NonlinearityType> {};

TEST_P(RoundTrip, SaveLoadPredictsTheSame) {
  const NarxModel m = Fit(GetParam(), NarxOrders::ThesisPreset());
  const std::string path = TempPath("roundtrip.json");
  SaveModel(path, m);
  const NarxModel back = LoadModel(path);
  const Dataset d = TwoByTwo();
  const auto& e = d.experiments()[0];
  EXPECT_LE((m.Predict(e.u, e.y) - back.Predict(e.u, e.y)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((m.Simulate(e.u, e.y) - back.Simulate(e.u, e.y)).cwiseAbs().maxCoeff(), 1e-12);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(AllMaps, RoundTrip,
                         ::testing::Values(NonlinearityType::kWavenet,
                                           NonlinearityType::kSigmoidnet,
                                           NonlinearityType::kLinear));

TEST(ModelFile, ArxRoundTripKeepsCoefficients) {
  const NarxModel m = FitArx(TwoByTwo(), NarxOrders::ThesisPreset());
  const NarxModel back = ModelFromJson(ModelToJson(m), "memory");
  EXPECT_EQ(back.structure(), ModelStructure::kArx);
  EXPECT_EQ(back.map(1).parameters(), m.map(1).parameters());
}

TEST(ModelFile, PlantStepEqualsFreeRunSimulationFromRest) {
  // nk >= 1 everywhere: the plant's zero-order hold and Simulate coincide.
  const NarxModel m = Fit(NonlinearityType::kWavenet, NarxOrders::Uniform(2, 2, 1, 2, 1));
  const std::string path = TempPath("plant.json");
  SaveModel(path, m);
  auto plant = LoadPlantModel(path);
  const Dataset data = TwoByTwo();
  const auto& e = data.experiments()[0];
  // Row 0 is the rest state; the plant's outputs before max_lag become the
  // simulation's initial conditions, after that both must agree.
  Eigen::MatrixXd plant_y = Eigen::MatrixXd::Zero(60, 2);
  for (Eigen::Index t = 1; t < 60; ++t) {
    const WheelSpeeds w = plant->Step({e.u(t - 1, 0), e.u(t - 1, 1)});
    plant_y.row(t) << w.left_rad_s, w.right_rad_s;
  }
  const Eigen::MatrixXd sim = m.Simulate(e.u.topRows(60), plant_y);
  EXPECT_LE((sim - plant_y).cwiseAbs().maxCoeff(), 1e-12);
  std::filesystem::remove(path);
}

TEST(ModelFile, PlantFeedsTheHeldCommandToDirectTerms) {
  // Thesis preset (nk = 0 terms): under a constant command the plant and a
  // simulation with that constant input agree.
  const NarxModel m = Fit(NonlinearityType::kWavenet, NarxOrders::ThesisPreset());
  ModelPlant plant(m);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Constant(30, 2, 0.7);
  const Eigen::MatrixXd sim = m.Simulate(u, Eigen::MatrixXd::Zero(30, 2));
  // Simulate starts from measured zeros for t < max_lag with u = 0.7 held
  // before; the plant from rest with u = 0 before: compare after the
  // memory of the start has gone (the model's poles are well inside |z| < 1).
  WheelSpeeds w;
  for (int t = 1; t < 30; ++t) w = plant.Step({0.7, 0.7});
  EXPECT_NEAR(w.left_rad_s, sim(29, 0), 1e-6);
  EXPECT_NEAR(w.right_rad_s, sim(29, 1), 1e-6);
  plant.Reset();
  const WheelSpeeds first = plant.Step({0.0, 0.0});
  EXPECT_NEAR(first.left_rad_s,
              m.map(0).Evaluate(Eigen::VectorXd::Zero(m.layout().dim(0)).eval().data()), 1e-12);
}

TEST(ModelFile, PlantNeedsTwoInputsAndTwoOutputs) {
  const Dataset d = test::MakeDataset(
      1, 100, 1, 1, 1, 1.0, [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
        return Eigen::VectorXd::Constant(1, 0.5 * y(t - 1, 0) + u(t - 1, 0));
      });
  EXPECT_THROW(ModelPlant(FitArx(d, NarxOrders::Uniform(1, 1, 1, 1, 1))), InputError);
}

TEST(ModelFile, MalformedFilesGiveClearErrors) {
  const std::string path = TempPath("bad.json");
  auto write = [&](const std::string& text) { std::ofstream(path) << text; };
  auto message = [&]() -> std::string {
    try {
      LoadModel(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  write("{not json");
  EXPECT_NE(message().find("not valid JSON"), std::string::npos);
  write(R"({"format": "something"})");
  EXPECT_NE(message().find("format"), std::string::npos);
  nlohmann::json j = ModelToJson(FitArx(TwoByTwo(), NarxOrders::ThesisPreset()));
  j["version"] = 99;
  write(j.dump());
  EXPECT_NE(message().find("version"), std::string::npos);
  j["version"] = 1;
  j["nonlinearities"][0]["linear"].erase(0);
  write(j.dump());
  EXPECT_NE(message().find("nonlinearities[0].linear"), std::string::npos);
  EXPECT_THROW(LoadModel(TempPath("does_not_exist.json")), InputError);
  std::filesystem::remove(path);
}

TEST(ModelFile, CommittedThesisModelLoadsAsAPlant) {
  auto plant =
      LoadPlantModel(std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json");
  EXPECT_DOUBLE_EQ(plant->sample_time_s(), 0.1);
  // 45 % duty on both sides: the robot moves forward, the right side slower.
  WheelSpeeds w;
  for (int k = 0; k < 50; ++k) w = plant->Step({9000.0, 9000.0});
  EXPECT_GT(w.left_rad_s, 2.0);
  EXPECT_GT(w.left_rad_s, w.right_rad_s);
}

// Drives `plant` from rest with the recorded commands: y(t) = Step(u(t-1)), y(0) = 0.
Eigen::MatrixXd RunPlant(PlantModel& plant, const Eigen::MatrixXd& u) {
  plant.Reset();
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(u.rows(), 2);
  for (Eigen::Index t = 1; t < u.rows(); ++t) {
    const WheelSpeeds w = plant.Step({u(t - 1, 0), u(t - 1, 1)});
    y(t, 0) = w.left_rad_s;
    y(t, 1) = w.right_rad_s;
  }
  return y;
}

TEST(ModelFile, HeldFreeRunIsThePlantsRun) {
  // The thesis preset has nk = 0 cross terms: as recorded they read u(t), the plant holds
  // u(t-1). SimulateHeld started from the plant's own first outputs is the plant's run.
  const std::string path = std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json";
  const NarxModel model = LoadModel(path);
  ASSERT_TRUE(model.has_direct_input_terms());
  ModelPlant plant(LoadModel(path));
  const RoleSplit data =
      LoadManifestData(std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml");
  for (const Experiment& e : data.validation.experiments()) {
    const Eigen::MatrixXd y_plant = RunPlant(plant, e.u);
    const Eigen::Index lag = model.layout().max_lag();
    const Eigen::MatrixXd held = model.SimulateHeld(e.u, y_plant.topRows(lag));
    EXPECT_LT((held - y_plant).cwiseAbs().maxCoeff(), 1e-9) << e.name;
    // The free run on the data as recorded is another model.
    EXPECT_GT((model.Simulate(e.u, y_plant.topRows(lag)) - y_plant).cwiseAbs().maxCoeff(), 0.1)
        << e.name;
  }
}

TEST(ModelFile, HeldScoreIsTheFitOfThePlantSimulation) {
  // The validation report's "held" fit equals the fit of the closed-loop simulator's plant
  // driven through the validation experiments by their recorded commands (they differ only
  // by the initial conditions: measured there, from rest here).
  const std::string path = std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json";
  const NarxModel model = LoadModel(path);
  ModelPlant plant(LoadModel(path));
  const RoleSplit data =
      LoadManifestData(std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml");
  const DatasetMetrics m = EvaluateModel(model, data.validation, /*score_held_inputs=*/true);
  ASSERT_TRUE(m.held_scored);
  const Eigen::Index lag = model.layout().max_lag();
  Eigen::MatrixXd y(m.samples, 2), sim(m.samples, 2);
  Eigen::Index at = 0;
  for (const Experiment& e : data.validation.experiments()) {
    const Eigen::Index n = e.samples() - lag;
    y.middleRows(at, n) = e.y.bottomRows(n);
    sim.middleRows(at, n) = RunPlant(plant, e.u).bottomRows(n);
    at += n;
  }
  ASSERT_EQ(at, m.samples);
  for (int i = 0; i < 2; ++i) {
    const OutputMetrics& o = m.outputs[static_cast<std::size_t>(i)];
    EXPECT_NEAR(o.fit_simulation_held_pct, FitPercent(y.col(i), sim.col(i)), 0.05) << o.name;
    EXPECT_NEAR(o.rmse_simulation_held, Rmse(y.col(i), sim.col(i)), 0.005) << o.name;
    EXPECT_TRUE(o.stable_free_run_held);
    // The two scores are of different models: they must not coincide.
    EXPECT_GT(std::abs(o.fit_simulation_held_pct - o.fit_simulation_pct), 1e-6) << o.name;
  }
}

TEST(ModelFile, HeldScoreEqualsTheRecordedOneWithoutDirectInputTerms) {
  NarxOrders o = NarxOrders::ThesisPreset();
  o.nk.setOnes();
  const NarxModel m = FitArx(TwoByTwo(), o);
  ASSERT_FALSE(m.has_direct_input_terms());
  const DatasetMetrics d = EvaluateModel(m, TwoByTwo(), /*score_held_inputs=*/true);
  for (const auto& out : d.outputs) {
    EXPECT_EQ(out.fit_simulation_held_pct, out.fit_simulation_pct);
    EXPECT_EQ(out.rmse_simulation_held, out.rmse_simulation);
  }
  EXPECT_FALSE(EvaluateModel(m, TwoByTwo()).held_scored);
  EXPECT_FALSE(MetricsToJson(EvaluateModel(m, TwoByTwo()))["outputs"][0].contains(
      "fit_simulation_held_pct"));
  EXPECT_TRUE(MetricsToJson(d)["outputs"][0].contains("fit_simulation_held_pct"));
}

}  // namespace
}  // namespace ugv

namespace ugv {
namespace {

TEST(ModelFile, SavingToADeviceWritesInPlaceAndKeepsTheDevice) {
  // A temporary file renamed over /dev/null would replace the device.
  const NarxModel m = FitArx(
      test::MakeDataset(1, 50, 1, 1, 3, 1.0,
                        [](const Eigen::MatrixXd& u, const Eigen::MatrixXd& y, Eigen::Index t) {
                          Eigen::VectorXd v(1);
                          v[0] = 0.5 * y(t - 1, 0) + u(t - 1, 0);
                          return v;
                        }),
      NarxOrders::Uniform(1, 1, 1, 1, 1));
  SaveModel("/dev/null", m);
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/null"));
  EXPECT_FALSE(std::filesystem::exists("/dev/null.tmp"));
  EXPECT_THROW(SaveModel(::testing::TempDir(), m), InputError);  // a directory
}

}  // namespace
}  // namespace ugv
