// Hybrid grey-box structures (src/ugv/sysid/greybox/hybrid.h): a grey box
// plus a residual network in its state derivative. It recovers a term the
// grey box lacks, round-trips through the model file, and runs as a plant.

#include "ugv/sysid/greybox/hybrid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/greybox/greybox_family.h"
#include "ugv/sysid/greybox/greybox_file.h"
#include "ugv/sysid/greybox/greybox_fit.h"
#include "ugv/sysid/greybox/greybox_registry.h"
#include "ugv/sysid/greybox/hybrid_fit.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/model_file.h"

namespace ugv {
namespace {

/// A tank filled by a pump and drained by Torricelli's law, with an optional
/// second loss the grey box does not know of (a leak growing with the level):
///   dh/dt = k_in u - k_out sqrt(h) - q h^2,   y = h
class Tank final : public GreyboxEquations<Tank> {
 public:
  explicit Tank(bool leak) : leak_(leak) {}
  std::string name() const override { return leak_ ? "test-leaky-tank" : "test-tank"; }
  std::string summary() const override { return "one tank, Torricelli outflow"; }
  std::vector<Channel> inputs() const override { return {{"u", "V"}}; }
  std::vector<Channel> outputs() const override { return {{"h", "m"}}; }
  std::vector<GreyboxState> states() const override { return {{"level", "m", 1.0}}; }
  int DefaultSubsteps(double) const override { return 2; }
  std::vector<GreyboxParameter> parameters() const override {
    std::vector<GreyboxParameter> p = {{"k_in", "m/s/V", 0.3, 0.0, 10.0, false, ""},
                                       {"k_out", "m^0.5/s", 0.2, 0.0, 10.0, false, ""}};
    if (leak_) p.push_back({"leak", "1/m/s", 0.0, 0.0, 1.0, false, ""});
    return p;
  }
  void InitialState(const double* y0, const double*, const double*, double* x0) const override {
    x0[0] = y0[0];
  }
  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::sqrt;
    dx[0] = p[0] * u[0] - p[1] * sqrt(SmoothPositive(x[0], 1e-3));
    if (leak_) dx[0] -= p[2] * x[0] * x[0];
  }
  template <typename T>
  void g(const T* x, const double*, const T*, T* y) const {
    y[0] = x[0];
  }

 private:
  bool leak_;
};

std::shared_ptr<const GreyboxStructure> TankStructure() {
  static const auto s = std::make_shared<const Tank>(false);
  return s;
}

constexpr double kKin = 0.5, kKout = 0.4, kLeak = 0.015;

/// The truth: a leaky tank driven by random pump levels held 20 s, 1 s
/// samples, white measurement noise of 0.005 m; levels between about 0.5 and 7 m.
Dataset LeakyTankData(int n, std::uint64_t seed) {
  auto truth_s = std::make_shared<const Tank>(true);
  GreyboxModel truth(truth_s, 1.0, truth_s->inputs(), truth_s->outputs());
  truth.mutable_parameters()[0].value = kKin;
  truth.mutable_parameters()[1].value = kKout;
  truth.mutable_parameters()[2].value = kLeak;
  Dataset d(1.0, truth_s->inputs(), truth_s->outputs());
  Rng rng(seed);
  Experiment e;
  e.name = "pump";
  e.u.resize(n, 1);
  double level = 0.0;
  for (int t = 0; t < n; ++t) {
    if (t % 20 == 0) level = rng.Uniform(0.5, 2.5);
    e.u(t, 0) = level;
  }
  e.y = truth.Simulate(e.u, Eigen::VectorXd::Constant(1, 2.0));
  for (int t = 0; t < n; ++t) e.y(t, 0) += 0.005 * rng.Normal();
  d.Add(std::move(e));
  return d;
}

/// The true state derivative (the leak included) at level h and pump u.
double TrueRate(double h, double u) { return kKin * u - kKout * std::sqrt(h) - kLeak * h * h; }

double ModelRate(const GreyboxModel& m, double h, double u) {
  const Eigen::VectorXd p = m.values();
  double dx = 0.0;
  m.structure().Derivative(&h, &u, p.data(), &dx);
  return dx;
}

double Rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / v.size()); }

GreyboxFitOptions TankFit() {
  GreyboxFitOptions o;
  o.lm.max_iterations = 50;
  o.windows = {150, 0};
  return o;
}

TEST(Hybrid, NamesParametersAndParsesItsName) {
  const auto s = GreyboxStructureNamed("cascaded-tanks+residual3", "test");
  EXPECT_EQ(s->name(), "cascaded-tanks+residual3");
  EXPECT_EQ(HybridUnits(*s), 3);
  ASSERT_NE(HybridBase(*s), nullptr);
  EXPECT_EQ(HybridBase(*s)->name(), "cascaded-tanks");
  const auto base = HybridBase(*s)->parameters();
  const auto p = s->parameters();
  // The base's, 8 fixed scalings (2 states, 1 input), 3 x 3 W1, 3 b1, 2 x 3 W2.
  ASSERT_EQ(p.size(), base.size() + 8 + 9 + 3 + 6);
  EXPECT_EQ(p[base.size()].name, "residual_x_centre_0");
  EXPECT_TRUE(p[base.size()].fixed);
  EXPECT_EQ(p[base.size() + 8].name, "residual_w1_0_0");
  EXPECT_EQ(p.back().name, "residual_w2_1_2");
  EXPECT_FALSE(p.back().fixed);
  EXPECT_EQ(FindGreyboxStructure("no-such-structure+residual3"), nullptr);
  EXPECT_EQ(FindGreyboxStructure("cascaded-tanks+residual0"), nullptr);
  EXPECT_THROW(GreyboxStructureNamed("cascaded-tanks+residual99", "test"), InputError);
  EXPECT_THROW(GreyboxStructureNamed("cascaded-tanks+residual2+residual2", "test"), InputError);
}

TEST(Hybrid, StartsAtItsGreyBox) {
  auto s = HybridStructure(TankStructure(), 4, "test");
  GreyboxModel m(s, 1.0, s->inputs(), s->outputs());
  InitialiseHybridWeights(m, 7);
  const Dataset d = LeakyTankData(200, 3);
  SetHybridScales(m, d);
  const GreyboxModel grey = HybridBaseModel(m);
  EXPECT_EQ(m.Simulate(d.experiments()[0]), grey.Simulate(d.experiments()[0]));
  EXPECT_NE(m.parameters()[static_cast<std::size_t>(m.IndexOf("residual_w1_0_0", "test"))].value,
            0.0);
}

/// How far the state derivative of `m` is from the true one over the levels
/// and pump voltages of `e` (root mean square), and the leak's own size there.
std::pair<double, double> DerivativeMiss(const GreyboxModel& m, const Experiment& e) {
  Eigen::VectorXd leak(e.samples()), miss(e.samples());
  for (Eigen::Index t = 0; t < e.samples(); ++t) {
    const double h = e.y(t, 0), u = e.u(t, 0);
    leak[t] = kLeak * h * h;
    miss[t] = ModelRate(m, h, u) - TrueRate(h, u);
  }
  return {Rms(miss), Rms(leak)};
}

// The hybrid fitted on the tank without the leak learns the leak (FitHybrid
// as `ugv identify --residual-units 4` runs it: the grey box first, then the
// network checked on the estimation data's tail and fitted jointly). Over the
// levels and pump voltages the estimation data visit, the grey box's state
// derivative misses the true one by 44 % of the leak's root mean square (what
// its two parameters cannot absorb of it). With the default prior (0.1: the
// network a small correction) the hybrid misses by 17 % and its free run on
// unseen data of the same kind is 3.6 times closer; with a wide prior (1)
// by 2 %, 30 times closer. Tolerances: 25 % and 2.5 times; 5 % and 10 times.
TEST(Hybrid, RecoversATermTheGreyBoxLacks) {
  const Dataset est = LeakyTankData(600, 11), val = LeakyTankData(600, 12);
  GreyboxModel grey(TankStructure(), 1.0, TankStructure()->inputs(), TankStructure()->outputs());
  FitGreybox(grey, est, TankFit());
  const auto [grey_miss, leak] = DerivativeMiss(grey, est.experiments()[0]);
  EXPECT_GT(grey_miss, 0.3 * leak);
  const double rmse_grey = EvaluateGreybox(grey, val).outputs[0].rmse_simulation;
  for (const double prior : {0.1, 1.0}) {
    auto s = HybridStructure(TankStructure(), 4, "test");
    GreyboxModel hybrid(s, 1.0, s->inputs(), s->outputs());
    InitialiseHybridWeights(hybrid, 1);
    HybridFitOptions o;
    o.fit = TankFit();
    o.prior = prior;
    const HybridFitSummary summary = FitHybrid(hybrid, est, o);
    // It predicted the held-out tail better than the grey box: kept.
    EXPECT_TRUE(summary.network) << prior;
    ASSERT_EQ(summary.tail_rmse_hybrid.size(), 2u);
    const double miss = DerivativeMiss(hybrid, est.experiments()[0]).first;
    const double rmse = EvaluateGreybox(hybrid, val).outputs[0].rmse_simulation;
    EXPECT_LT(miss, (prior < 0.5 ? 0.25 : 0.05) * leak) << prior << ": grey box " << grey_miss;
    EXPECT_LT(rmse, (prior < 0.5 ? 0.4 : 0.1) * rmse_grey) << prior << ": grey box " << rmse_grey;
  }
}

/// A hybrid of `base` with every weight and scaling away from its default.
GreyboxModel RandomHybrid(const std::string& base, int units, double ts, std::uint64_t seed) {
  auto s = GreyboxStructureNamed(base + "+residual" + std::to_string(units), "test");
  GreyboxModel m(s, ts, s->inputs(), s->outputs());
  InitialiseHybridWeights(m, seed);
  Rng rng(seed + 100);
  for (auto& p : m.mutable_parameters()) {
    if (p.name.rfind("residual_w2_", 0) == 0) p.value = rng.Uniform(-0.5, 0.5);
    if (p.name.rfind("residual_x_centre_", 0) == 0) p.value = rng.Uniform(0.0, 3.0);
  }
  return m;
}

TEST(Hybrid, JacobianMatchesFiniteDifferences) {
  GreyboxModel m = RandomHybrid("cascaded-tanks", 3, 4.0, 5);
  m.set_initial_states(InitialStates::kFixed);
  m.set_fixed_initial_state(Eigen::Vector2d(4.0, 3.0));
  Dataset d(4.0, m.inputs(), m.outputs());
  Experiment e;
  e.name = "pump";
  e.u.resize(60, 1);
  for (int t = 0; t < 60; ++t) e.u(t, 0) = t < 20 ? 3.0 : 6.0;
  e.y = m.Simulate(e.u, m.fixed_initial_state()) * 1.03;
  d.Add(std::move(e));
  Eigen::MatrixXd J;
  const Eigen::VectorXd r0 = GreyboxResiduals(m, d, &J);
  std::vector<std::size_t> free;
  for (std::size_t k = 0; k < m.parameters().size(); ++k)
    if (!m.parameters()[k].fixed) free.push_back(k);
  ASSERT_EQ(J.cols(), static_cast<Eigen::Index>(free.size()));
  ASSERT_GT(J.cols(), kGreyboxJetStride);  // several derivative passes
  for (std::size_t j = 0; j < free.size(); ++j) {
    GreyboxModel plus = m, minus = m;
    const double v = m.parameters()[free[j]].value, h = 1e-6 * std::max(1e-2, std::fabs(v));
    plus.mutable_parameters()[free[j]].value = v + h;
    minus.mutable_parameters()[free[j]].value = v - h;
    const Eigen::VectorXd fd = (GreyboxResiduals(plus, d) - GreyboxResiduals(minus, d)) / (2.0 * h);
    const Eigen::VectorXd ad = J.col(static_cast<Eigen::Index>(j));
    EXPECT_LT((ad - fd).norm(), 1e-5 * std::max(1e-9, fd.norm())) << m.parameters()[free[j]].name;
  }
}

class HybridFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("ugv_hybrid_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(HybridFile, SavedModelReloadsAndRunsBitForBit) {
  GreyboxModel m = RandomHybrid("cascaded-tanks", 4, 4.0, 9);
  m.set_initial_states(InitialStates::kData);
  const std::string path = (dir_ / "m.json").string();
  SaveGreyboxModel(path, m);
  EXPECT_EQ(ReadModelJson(path)["greybox"], "cascaded-tanks+residual4");
  const std::unique_ptr<IdentifiedModel> back = LoadIdentifiedModel(path);
  const auto* g = dynamic_cast<const GreyboxIdentified*>(back.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->greybox().structure().name(), "cascaded-tanks+residual4");
  ASSERT_EQ(g->greybox().parameters().size(), m.parameters().size());
  for (std::size_t k = 0; k < m.parameters().size(); ++k)
    EXPECT_EQ(g->greybox().parameters()[k].value, m.parameters()[k].value)
        << m.parameters()[k].name;
  Experiment e;
  e.name = "pump";
  e.u.resize(80, 1);
  for (int t = 0; t < 80; ++t) e.u(t, 0) = 2.0 + 3.0 * std::sin(0.1 * t);
  e.y = Eigen::MatrixXd::Constant(80, 1, 4.0);
  const Eigen::MatrixXd a = m.Simulate(e), b = g->Run(e).simulated;
  ASSERT_TRUE(a.allFinite());
  EXPECT_EQ(a, b);
}

TEST(HybridPlant, StepsAsTheFreeRunFromRest) {
  GreyboxModel m = RandomHybrid("devastator-tracks", 3, 0.1, 4);
  m.set_initial_states(InitialStates::kFixed);
  for (auto& p : m.mutable_parameters()) {
    // Rates of the order of the wheel speeds' (rad/s per second), states about 0.
    if (p.name.rfind("residual_rate_scale_", 0) == 0) p.value = 20.0;
    if (p.name.rfind("residual_x_centre_", 0) == 0) p.value = 1.0;
    if (p.name.rfind("residual_u_scale_", 0) == 0) p.value = 8000.0;
  }
  Eigen::MatrixXd u(40, 2);
  for (int t = 0; t < 40; ++t) u.row(t) << 9000.0 - 200.0 * t, 6000.0;
  const Eigen::MatrixXd y = m.Simulate(u, Eigen::VectorXd::Zero(4));
  ASSERT_TRUE(y.allFinite());
  // The network changes the run: it is not the grey box's.
  EXPECT_GT((y - HybridBaseModel(m).Simulate(u, Eigen::VectorXd::Zero(4))).cwiseAbs().maxCoeff(),
            1e-3);
  const std::unique_ptr<PlantModel> plant = GreyboxIdentified(m).MakePlant();
  for (int t = 1; t < 40; ++t) {
    const WheelSpeeds w = plant->Step({u(t - 1, 0), u(t - 1, 1)});
    EXPECT_EQ(w.left_rad_s, y(t, 0));
    EXPECT_EQ(w.right_rad_s, y(t, 1));
  }
}

}  // namespace
}  // namespace ugv
