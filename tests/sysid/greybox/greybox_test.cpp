// Grey-box models (src/ugv/sysid/greybox*.h): estimation, derivatives,
// bounds, the model file and the plant.

#include "ugv/sysid/greybox/greybox.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/greybox/greybox_file.h"
#include "ugv/sysid/greybox/greybox_fit.h"
#include "ugv/sysid/greybox/greybox_registry.h"
#include "ugv/sysid/model_file.h"

namespace ugv {
namespace {

/// A mass on a spring with linear and quadratic damping, driven by a force:
///   x0' = x1,  x1' = (k_u u - k x0 - c x1 - d x1 |x1|) / m,   y = x0
class Oscillator final : public GreyboxEquations<Oscillator> {
 public:
  std::string name() const override { return "test-oscillator"; }
  std::string summary() const override { return "spring-mass with nonlinear damping"; }
  std::vector<Channel> inputs() const override { return {{"force", "N"}}; }
  std::vector<Channel> outputs() const override { return {{"position", "m"}}; }
  std::vector<GreyboxState> states() const override {
    return {{"position", "m", 1.0}, {"velocity", "m/s", 1.0}};
  }
  int DefaultSubsteps(double ts_s) const override {
    return std::max(1, static_cast<int>(ts_s / 0.05));
  }
  std::vector<GreyboxParameter> parameters() const override {
    return {{"gain", "m/s^2/N", 1.0, 0.0, 10.0, false, ""},
            {"stiffness", "1/s^2", 2.0, 0.0, 50.0, false, ""},
            {"damping", "1/s", 0.5, 0.0, 10.0, false, ""},
            {"drag", "1/m", 0.3, 0.0, 10.0, false, ""},
            {"mass", "-", 1.0, 0.1, 10.0, true, ""}};
  }
  void InitialState(const double* y0, const double*, const double*, double* x0) const override {
    x0[0] = y0[0];
    x0[1] = 0.0;
  }
  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::abs;
    dx[0] = x[1];
    dx[1] = (p[0] * u[0] - p[1] * x[0] - p[2] * x[1] - p[3] * x[1] * abs(x[1])) / p[4];
  }
  template <typename T>
  void g(const T* x, const double*, const T*, T* y) const {
    y[0] = x[0];
  }
};

std::shared_ptr<const GreyboxStructure> OscillatorStructure() {
  static const auto s = std::make_shared<const Oscillator>();
  return s;
}

const Eigen::Vector4d kTruth(1.5, 3.0, 0.8, 0.4);

GreyboxModel TrueOscillator(InitialStates mode) {
  GreyboxModel m(OscillatorStructure(), 0.1, {{"force", "N"}}, {{"position", "m"}});
  for (int k = 0; k < 4; ++k) m.mutable_parameters()[static_cast<std::size_t>(k)].value = kTruth[k];
  m.set_initial_states(mode);
  return m;
}

/// Two experiments of piecewise-constant random forces (held 1 s), the
/// second starting away from rest at x0 = (0.5, -0.3); optional white noise.
Dataset OscillatorData(double noise_std, std::uint64_t seed, int n = 200) {
  const GreyboxModel truth = TrueOscillator(InitialStates::kFixed);
  Dataset d(0.1, {{"force", "N"}}, {{"position", "m"}});
  Rng rng(seed);
  for (int e = 0; e < 2; ++e) {
    Experiment x;
    x.name = e == 0 ? "rest" : "moving";
    x.u.resize(n, 1);
    double level = 0.0;
    for (int t = 0; t < n; ++t) {
      if (t % 10 == 0) level = rng.Uniform(-2.0, 2.0);
      x.u(t, 0) = level;
    }
    const Eigen::Vector2d x0 = e == 0 ? Eigen::Vector2d(0.0, 0.0) : Eigen::Vector2d(0.5, -0.3);
    x.y = truth.Simulate(x.u, x0);
    for (int t = 0; t < n; ++t) x.y(t, 0) += noise_std * rng.Normal();
    d.Add(std::move(x));
  }
  return d;
}

GreyboxModel Perturbed(InitialStates mode) {
  GreyboxModel m = TrueOscillator(mode);
  const double factor[4] = {1.3, 0.75, 1.4, 0.6};
  for (int k = 0; k < 4; ++k)
    m.mutable_parameters()[static_cast<std::size_t>(k)].value *= factor[k];
  return m;
}

GreyboxFitOptions QuickFit() {
  GreyboxFitOptions o;
  o.lm.max_iterations = 60;
  o.windows = {50, 0};  // multiple shooting, then whole experiments
  return o;
}

TEST(Greybox, RecoversParametersAndInitialStatesFromNoiseFreeSimulation) {
  const Dataset d = OscillatorData(0.0, 7);
  GreyboxModel m = Perturbed(InitialStates::kFit);
  FitGreybox(m, d, QuickFit());
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(m.parameters()[static_cast<std::size_t>(k)].value, kTruth[k], 1e-6 * kTruth[k])
        << m.parameters()[static_cast<std::size_t>(k)].name;
  ASSERT_EQ(m.estimate().initial_states.size(), 2u);
  EXPECT_NEAR(m.estimate().initial_states[1][0], 0.5, 1e-6);
  EXPECT_NEAR(m.estimate().initial_states[1][1], -0.3, 1e-6);
}

TEST(Greybox, IntervalsCoverTheTruthAtNoise) {
  const Dataset d = OscillatorData(0.02, 11, 400);
  GreyboxModel m = Perturbed(InitialStates::kFit);
  FitGreybox(m, d, QuickFit());
  ASSERT_EQ(m.estimate().covariance, "ok");
  for (std::size_t k = 0; k < 4; ++k) {
    const auto [lo, hi] = GreyboxInterval(m, k);
    EXPECT_LT(lo, kTruth[static_cast<Eigen::Index>(k)]) << m.parameters()[k].name;
    EXPECT_GT(hi, kTruth[static_cast<Eigen::Index>(k)]) << m.parameters()[k].name;
    // Informative: the interval is narrower than the parameter itself.
    EXPECT_LT(hi - lo, 0.5 * kTruth[static_cast<Eigen::Index>(k)]) << m.parameters()[k].name;
  }
  // The noise level is estimated: weighted residual variance ~ (0.02 / std y)^2.
  EXPECT_GT(m.estimate().noise_variance, 0.0);
}

/// Central differences of the weighted residuals in the free parameters.
Eigen::MatrixXd FiniteDifferenceJacobian(GreyboxModel m, const Dataset& d) {
  const Eigen::VectorXd r0 = GreyboxResiduals(m, d);
  std::vector<int> free;
  for (std::size_t k = 0; k < m.parameters().size(); ++k)
    if (!m.parameters()[k].fixed) free.push_back(static_cast<int>(k));
  Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(free.size()));
  for (std::size_t j = 0; j < free.size(); ++j) {
    GreyboxParameter& p = m.mutable_parameters()[static_cast<std::size_t>(free[j])];
    const double v = p.value, h = 1e-6 * std::max(1e-3, std::fabs(v));
    p.value = v + h;
    const Eigen::VectorXd rp = GreyboxResiduals(m, d);
    p.value = v - h;
    const Eigen::VectorXd rm = GreyboxResiduals(m, d);
    p.value = v;
    J.col(static_cast<Eigen::Index>(j)) = (rp - rm) / (2 * h);
  }
  return J;
}

void ExpectJacobianMatchesFiniteDifferences(const GreyboxModel& m, const Dataset& d) {
  Eigen::MatrixXd J;
  GreyboxResiduals(m, d, &J);
  const Eigen::MatrixXd F = FiniteDifferenceJacobian(m, d);
  ASSERT_EQ(J.cols(), F.cols());
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    const double scale = std::max(1e-9, F.col(j).norm());
    EXPECT_LT((J.col(j) - F.col(j)).norm() / scale, 1e-5) << "column " << j;
  }
}

TEST(Greybox, AutodiffJacobianMatchesFiniteDifferences) {
  ExpectJacobianMatchesFiniteDifferences(Perturbed(InitialStates::kFixed),
                                         OscillatorData(0.0, 3, 60));
}

TEST(Greybox, DevastatorJacobianMatchesFiniteDifferences) {
  // Both sides driven through the dead zone and turning, 3 s at 10 Hz.
  auto structure = GreyboxStructureNamed("devastator-tracks", "test");
  GreyboxModel m(structure, 0.1, structure->inputs(), structure->outputs());
  m.set_initial_states(InitialStates::kFixed);
  Dataset d(0.1, structure->inputs(), structure->outputs());
  Experiment e;
  e.name = "drive";
  const int n = 30;
  e.u.resize(n, 2);
  for (int t = 0; t < n; ++t) {
    e.u(t, 0) = t < 10 ? 2500.0 : 9000.0;
    e.u(t, 1) = t < 15 ? 7000.0 : -6000.0;
  }
  e.y = m.Simulate(e.u, Eigen::VectorXd::Zero(4)) * 1.05;
  d.Add(std::move(e));
  ExpectJacobianMatchesFiniteDifferences(m, d);
}

TEST(Greybox, CascadedTanksJacobianMatchesFiniteDifferences) {
  // Every parameter free but the scale h1 and the smoothing, the optional
  // terms at their neutral values (pump threshold 0, Torricelli exponents,
  // linear sensor): their derivatives must be there too. The pump alternates
  // between a level that drains the tanks and one that overflows both.
  auto structure = GreyboxStructureNamed("cascaded-tanks", "test");
  // 16 RK4 steps per sample keep the overflow switches' stiff slope
  // (|lambda| ~ k4 u / 2e ~ 3.5/s here) inside RK4's stability region.
  GreyboxModel m(structure, 4.0, structure->inputs(), structure->outputs(), 16);
  for (auto& p : m.mutable_parameters()) p.fixed = p.name == "h1" || p.name == "overflow_smoothing";
  m.set_initial_states(InitialStates::kFixed);
  m.set_fixed_initial_state(Eigen::Vector2d(4.0, 3.0));
  Dataset d(4.0, structure->inputs(), structure->outputs());
  Experiment e;
  e.name = "pump";
  const int n = 160;
  e.u.resize(n, 1);
  for (int t = 0; t < n; ++t) e.u(t, 0) = t < 20 || (t >= 100 && t < 130) ? 2.0 : 8.0;
  e.y = m.Simulate(e.u, m.fixed_initial_state()) * 1.03;
  e.y.array() += 0.2;
  d.Add(std::move(e));
  ExpectJacobianMatchesFiniteDifferences(m, d);
}

TEST(Greybox, MotorPositionJacobianMatchesFiniteDifferences) {
  // Every parameter free (the Stribeck speed and the smoothing too), the motor
  // driven through stick (|u| below the break-away) and slip, 1.5 s at 100 Hz.
  auto structure = GreyboxStructureNamed("motor-position", "test");
  GreyboxModel m(structure, 0.01, structure->inputs(), structure->outputs());
  for (auto& p : m.mutable_parameters()) p.fixed = false;
  m.set_initial_states(InitialStates::kFixed);
  Dataset d(0.01, structure->inputs(), structure->outputs());
  Experiment e;
  e.name = "drive";
  const int n = 150;
  e.u.resize(n, 1);
  for (int t = 0; t < n; ++t) e.u(t, 0) = t < 30 ? 0.3 : (t < 90 ? 2.0 : -1.5);
  e.y = m.Simulate(e.u, Eigen::VectorXd::Zero(2)) * 1.04;
  d.Add(std::move(e));
  ExpectJacobianMatchesFiniteDifferences(m, d);
}

TEST(Greybox, MotorSpeedJacobianMatchesFiniteDifferences) {
  // Every parameter free, the smoothing too; the motor driven up, coasting
  // down through zero speed (the Coulomb term's smoothed sign), 1 s at 100 Hz.
  auto structure = GreyboxStructureNamed("motor-speed", "test");
  GreyboxModel m(structure, 0.01, structure->inputs(), structure->outputs());
  for (auto& p : m.mutable_parameters()) p.fixed = false;
  m.mutable_parameters()[static_cast<std::size_t>(m.IndexOf("sensor_offset", "test"))].value = 0.3;
  m.set_initial_states(InitialStates::kFixed);
  Dataset d(0.01, structure->inputs(), structure->outputs());
  Experiment e;
  e.name = "drive";
  const int n = 100;
  e.u.resize(n, 1);
  for (int t = 0; t < n; ++t) e.u(t, 0) = t < 40 ? 1.0 : (t < 70 ? 0.0 : -0.5);
  e.y = m.Simulate(e.u, Eigen::VectorXd::Zero(1)) * 1.04;
  d.Add(std::move(e));
  ExpectJacobianMatchesFiniteDifferences(m, d);
}

TEST(Greybox, FixedParametersKeepTheirValuesAndBoundsHold) {
  const Dataset d = OscillatorData(0.0, 5, 100);
  GreyboxModel m = Perturbed(InitialStates::kFixed);
  GreyboxParameter& damping = m.mutable_parameters()[2];
  damping.fixed = true;
  damping.value = 0.9;  // wrong, but fixed
  GreyboxParameter& stiffness = m.mutable_parameters()[1];
  stiffness.upper = 2.5;  // the truth (3.0) lies above the bound
  GreyboxFitOptions o = QuickFit();
  o.windows = {0};
  o.lm.max_iterations = 30;
  FitGreybox(m, d, o);
  EXPECT_EQ(m.parameters()[2].value, 0.9);
  EXPECT_LE(m.parameters()[1].value, 2.5);
  EXPECT_NEAR(m.parameters()[1].value, 2.5, 1e-9);   // pressed against the bound
  EXPECT_TRUE(std::isnan(m.estimate().std_dev[2]));  // a fixed parameter has no interval
}

TEST(Greybox, FurtherStartsKeepTheLowestCostAndAreDeterministic) {
  const Dataset d = OscillatorData(0.02, 13, 120);
  GreyboxFitOptions o = QuickFit();
  o.lm.max_iterations = 15;
  GreyboxModel one = Perturbed(InitialStates::kFixed);
  const GreyboxFitSummary s1 = FitGreybox(one, d, o);
  o.starts = 4;
  o.seed = 9;
  GreyboxModel four = Perturbed(InitialStates::kFixed), again = Perturbed(InitialStates::kFixed);
  const GreyboxFitSummary s4 = FitGreybox(four, d, o);
  FitGreybox(again, d, o);
  EXPECT_LE(s4.lm.final_cost, s1.lm.final_cost);
  EXPECT_GE(s4.best_start, 1);
  EXPECT_LE(s4.best_start, 4);
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_EQ(four.parameters()[k].value, again.parameters()[k].value);
}

/// x' = rate (a - 1) x + u, y = x: stable for a < 1, and a free run of 400 s
/// overflows to infinity for a > ~1.7 at rate 5.
class Drift final : public GreyboxEquations<Drift> {
 public:
  std::string name() const override { return "test-drift"; }
  std::string summary() const override { return "first-order lag that turns unstable"; }
  std::vector<Channel> inputs() const override { return {{"u", "-"}}; }
  std::vector<Channel> outputs() const override { return {{"y", "-"}}; }
  std::vector<GreyboxState> states() const override { return {{"x", "-", 1.0}}; }
  int DefaultSubsteps(double) const override { return 1; }
  std::vector<GreyboxParameter> parameters() const override {
    return {{"a", "-", 0.9, 0.0, 10.0, false, ""}, {"rate", "1/s", 5.0, 0.0, 10.0, true, ""}};
  }
  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    dx[0] = p[1] * (p[0] - 1.0) * x[0] + u[0];
  }
  template <typename T>
  void g(const T* x, const double*, const T*, T* y) const {
    y[0] = x[0];
  }
};

TEST(Greybox, AStartWhoseFreeRunDivergesIsNotKept) {
  // Further starts draw a in [0.3, 2.7]; those above ~1.7 overflow, and Ceres
  // reports the cost it cannot evaluate as -1: that must not beat the
  // converged starts.
  auto s = std::make_shared<const Drift>();
  GreyboxModel truth(s, 0.1, s->inputs(), s->outputs());
  truth.mutable_parameters()[0].value = 0.8;
  truth.set_initial_states(InitialStates::kFixed);
  Dataset d(0.1, s->inputs(), s->outputs());
  Experiment x;
  x.name = "steps";
  x.u.resize(4000, 1);
  for (int t = 0; t < 4000; ++t) x.u(t, 0) = (t / 50) % 2 == 0 ? 1.0 : -1.0;
  x.y = truth.Simulate(x.u, Eigen::VectorXd::Zero(1));
  d.Add(std::move(x));
  GreyboxModel m(s, 0.1, s->inputs(), s->outputs());
  m.set_initial_states(InitialStates::kFixed);
  GreyboxFitOptions o;
  o.windows = {0};
  o.starts = 8;
  o.seed = 3;
  const GreyboxFitSummary summary = FitGreybox(m, d, o);
  EXPECT_GE(summary.lm.final_cost, 0.0);
  EXPECT_NEAR(m.parameters()[0].value, 0.8, 1e-6);
}

TEST(Greybox, TheEstimationDataStartsFromTheFittedStates) {
  const Dataset d = OscillatorData(0.0, 7);
  GreyboxModel m = Perturbed(InitialStates::kFit);
  FitGreybox(m, d, QuickFit());
  const auto fitted = GreyboxFreeRuns(m, d, GreyboxStart::kEstimated);
  const auto from_data = GreyboxFreeRuns(m, d, GreyboxStart::kData);
  // Noise-free data: the fitted states reproduce it; from its first sample
  // the second experiment (which starts moving) starts at rest and misses.
  const Experiment& moving = d.experiments()[1];
  EXPECT_LT((fitted[1] - moving.y).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((from_data[1] - moving.y).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_LT(EvaluateGreybox(m, d, GreyboxStart::kEstimated).outputs[0].rmse_simulation, 1e-6);
  // An experiment without a fitted state of its name starts from its data.
  Dataset unseen(d.sample_time_s(), d.inputs(), d.outputs());
  Experiment e = moving;
  e.name = "unseen";
  unseen.Add(std::move(e));
  EXPECT_EQ((GreyboxFreeRuns(m, unseen, GreyboxStart::kEstimated)[0] - from_data[1])
                .cwiseAbs()
                .maxCoeff(),
            0.0);
}

TEST(Greybox, CascadedTanksStartsFromTheLevelItsSensorReads) {
  auto s = GreyboxStructureNamed("cascaded-tanks", "test");
  GreyboxModel m(s, 4.0, s->inputs(), s->outputs());
  auto set = [&](const std::string& name, double v) {
    m.mutable_parameters()[static_cast<std::size_t>(m.IndexOf(name, "test"))].value = v;
  };
  set("sensor_offset", 0.8);
  set("sensor_quadratic", 0.2);
  set("sensor_cubic", 0.07);
  for (double y0 : {0.8, 3.0, 6.5, 10.0}) {
    const Eigen::VectorXd x0 =
        m.InitialState(Eigen::VectorXd::Constant(1, 2.0), Eigen::VectorXd::Constant(1, y0));
    Eigen::MatrixXd u(1, 1);
    u << 2.0;
    EXPECT_NEAR(m.Simulate(u, x0)(0, 0), y0, 1e-9) << y0;  // y_0 = g(x_0)
    EXPECT_GE(x0[1], 0.0);
  }
}

TEST(Greybox, StartOutsideTheBoundsIsRefused) {
  GreyboxModel m = Perturbed(InitialStates::kFixed);
  m.mutable_parameters()[0].value = 20.0;  // upper bound 10
  try {
    FitGreybox(m, OscillatorData(0.0, 5, 40));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("parameter gain = 20"), std::string::npos) << e.what();
  }
}

class GreyboxFile : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!FindGreyboxStructure("test-oscillator")) RegisterGreyboxStructure(OscillatorStructure());
    dir_ = std::filesystem::temp_directory_path() /
           ("ugv_greybox_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(GreyboxFile, SaveLoadSimulatesIdentically) {
  const Dataset d = OscillatorData(0.01, 2, 100);
  GreyboxModel m = Perturbed(InitialStates::kData);
  GreyboxFitOptions o = QuickFit();
  o.lm.max_iterations = 5;
  FitGreybox(m, d, o);
  const std::string path = (dir_ / "m.json").string();
  SaveGreyboxModel(path, m);
  EXPECT_EQ(ModelFileStructure(path), "greybox");
  const GreyboxModel back = LoadGreyboxModel(path);
  for (const auto& e : d.experiments())
    EXPECT_LT((back.Simulate(e) - m.Simulate(e)).cwiseAbs().maxCoeff(), 1e-12);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(back.parameters()[k].value, m.parameters()[k].value);
    EXPECT_EQ(back.estimate().std_dev[k], m.estimate().std_dev[k]);
  }
}

TEST_F(GreyboxFile, ParameterOutsideItsBoundsIsRefused) {
  const std::string path = (dir_ / "m.json").string();
  SaveGreyboxModel(path, TrueOscillator(InitialStates::kData));
  nlohmann::json j = ReadModelJson(path);
  j["parameters"][1]["value"] = 80.0;  // stiffness, upper bound 50
  std::ofstream(path) << j.dump();
  try {
    LoadGreyboxModel(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("parameter stiffness = 80"), std::string::npos) << what;
    EXPECT_NE(what.find("outside its bounds [0, 50]"), std::string::npos) << what;
  }
}

TEST_F(GreyboxFile, UnknownAndMissingParametersAreRefused) {
  const std::string path = (dir_ / "m.json").string();
  SaveGreyboxModel(path, TrueOscillator(InitialStates::kData));
  nlohmann::json j = ReadModelJson(path);
  j["parameters"][1]["name"] = "stifness";
  std::ofstream(path) << j.dump();
  EXPECT_THROW(LoadGreyboxModel(path), InputError);
  j["parameters"].erase(1);
  std::ofstream(path) << j.dump();
  try {
    LoadGreyboxModel(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("parameter stiffness of test-oscillator is missing"),
              std::string::npos)
        << e.what();
  }
}

TEST(GreyboxPlant, StepsAsTheFreeRunFromRest) {
  auto structure = GreyboxStructureNamed("devastator-tracks", "test");
  GreyboxModel m(structure, 0.1, structure->inputs(), structure->outputs());
  m.set_initial_states(InitialStates::kFixed);
  Eigen::MatrixXd u(40, 2);
  for (int t = 0; t < 40; ++t) u.row(t) << 9000.0 - 200.0 * t, 6000.0;
  const Eigen::MatrixXd y = m.Simulate(u, Eigen::VectorXd::Zero(4));
  GreyboxPlant plant(m);
  for (int t = 1; t < 40; ++t) {
    const WheelSpeeds w = plant.Step({u(t - 1, 0), u(t - 1, 1)});
    EXPECT_NEAR(w.left_rad_s, y(t, 0), 1e-12);
    EXPECT_NEAR(w.right_rad_s, y(t, 1), 1e-12);
  }
  // Dead zone: 2000 us (10 % duty) is below the stiction of both default sides.
  plant.Reset();
  WheelSpeeds w;
  for (int t = 0; t < 30; ++t) w = plant.Step({2000.0, 2000.0});
  EXPECT_LT(std::fabs(w.left_rad_s), 0.17);  // below one encoder count per sample
}

}  // namespace
}  // namespace ugv
