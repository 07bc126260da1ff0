// Identify(request) and the IdentifiedModel interface: a model family defined
// only in this test is registered, fitted through Identify, validated, saved,
// reloaded and flown as a plant, with no edit anywhere else; and the request
// validates itself against the option tables of the families.

#include "ugv/sysid/identify.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/simulator.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"

namespace ugv {
namespace {

// ---- a toy family: per output i, y_i(t) = a_i y_i(t-1) + b_i u_i(t-1)

struct ToyCoefficients {
  Eigen::VectorXd a, b;
};

// The free run from the first measured sample.
Eigen::MatrixXd ToySimulate(const ToyCoefficients& c, const Eigen::MatrixXd& u,
                            const Eigen::MatrixXd& y) {
  Eigen::MatrixXd out(u.rows(), c.a.size());
  out.row(0) = y.row(0);
  for (Eigen::Index t = 1; t < u.rows(); ++t)
    for (Eigen::Index i = 0; i < c.a.size(); ++i)
      out(t, i) = c.a[i] * out(t - 1, i) + c.b[i] * u(t - 1, i);
  return out;
}

class ToyPlant final : public PlantModel {
 public:
  ToyPlant(ToyCoefficients c, double ts) : c_(std::move(c)), ts_(ts) {}
  double sample_time_s() const override { return ts_; }
  void Reset() override { y_ = {0.0, 0.0}; }
  WheelSpeeds Step(const PwmCommand& u) override {
    y_[0] = c_.a[0] * y_[0] + c_.b[0] * u.left_us;
    y_[1] = c_.a[1] * y_[1] + c_.b[1] * u.right_us;
    return {y_[0], y_[1]};
  }
  std::string Describe() const override { return "toy"; }

 private:
  ToyCoefficients c_;
  double ts_;
  std::array<double, 2> y_{0.0, 0.0};
};

class ToyModel final : public IdentifiedModel {
 public:
  ToyModel(ToyCoefficients c, double ts, std::vector<Channel> in, std::vector<Channel> out)
      : c_(std::move(c)), ts_(ts), in_(std::move(in)), out_(std::move(out)) {}
  const ToyCoefficients& coefficients() const { return c_; }
  std::unique_ptr<IdentifiedModel> Clone() const override {
    return std::make_unique<ToyModel>(*this);
  }
  std::string structure() const override { return "toy"; }
  std::string Describe() const override { return "toy first-order lag per output"; }
  int num_parameters() const override { return static_cast<int>(2 * c_.a.size()); }
  double sample_time_s() const override { return ts_; }
  const std::vector<Channel>& inputs() const override { return in_; }
  const std::vector<Channel>& outputs() const override { return out_; }
  Eigen::Index initial_samples() const override { return 1; }
  ModelRuns Run(const Experiment& x) const override {
    Eigen::MatrixXd pred(x.u.rows(), c_.a.size());
    pred.row(0) = x.y.row(0);
    for (Eigen::Index t = 1; t < x.u.rows(); ++t)
      for (Eigen::Index i = 0; i < c_.a.size(); ++i)
        pred(t, i) = c_.a[i] * x.y(t - 1, i) + c_.b[i] * x.u(t - 1, i);
    return {pred, ToySimulate(c_, x.u, x.y)};
  }
  DatasetMetrics Evaluate(const Dataset& data, EvaluationStart) const override {
    std::vector<Eigen::MatrixXd> pred, sim;
    for (const auto& x : data.experiments()) {
      ModelRuns r = Run(x);
      pred.push_back(r.predicted);
      sim.push_back(r.simulated);
    }
    return ScoreRuns(data, pred, sim, nullptr, 1, OutputEnvelope::Around(data), num_parameters());
  }
  std::vector<ResidualSegment> ResidualSegments(const Dataset& data,
                                                EvaluationStart) const override {
    std::vector<ResidualSegment> out;
    for (const auto& x : data.experiments()) {
      const Eigen::Index n = x.samples() - 1;
      out.push_back({x.y.bottomRows(n) - Run(x).predicted.bottomRows(n), x.u.bottomRows(n)});
    }
    return out;
  }
  nlohmann::json ToJson(const nlohmann::json& provenance) const override {
    nlohmann::json j = {{"format", "ugv-sysid-model"},
                        {"version", 1},
                        {"structure", "toy"},
                        {"sample_time_s", ts_},
                        {"inputs", ChannelsToJson(in_)},
                        {"outputs", ChannelsToJson(out_)},
                        {"a", std::vector<double>(c_.a.data(), c_.a.data() + c_.a.size())},
                        {"b", std::vector<double>(c_.b.data(), c_.b.data() + c_.b.size())}};
    j["provenance"] = provenance;
    return j;
  }
  std::unique_ptr<PlantModel> MakePlant() const override {
    CheckPlantChannels(in_, out_);
    return std::make_unique<ToyPlant>(c_, ts_);
  }

 private:
  ToyCoefficients c_;
  double ts_;
  std::vector<Channel> in_, out_;
};

class ToyFamily final : public ModelFamily {
 public:
  std::string name() const override { return "toy"; }
  std::string summary() const override { return "a first-order lag per output (a test's family)"; }
  std::vector<IdentifyOption> options() const override {
    return {IdentifyOption::Number("toy-pole-max", "Largest |a|", "0.999", 0.0, 1.0).Selecting()};
  }
  std::vector<std::string> file_structures() const override { return {"toy"}; }
  std::unique_ptr<IdentifiedModel> FromJson(const nlohmann::json& j,
                                            const std::string& where) const override {
    ToyCoefficients c;
    const auto a = j.at("a").get<std::vector<double>>(), b = j.at("b").get<std::vector<double>>();
    c.a = Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(a.size()));
    c.b = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
    return std::make_unique<ToyModel>(c, JsonNumber(j, "sample_time_s", where),
                                      ChannelsFromJson(j.at("inputs"), where + ".inputs"),
                                      ChannelsFromJson(j.at("outputs"), where + ".outputs"));
  }
  // Least squares of [y(t-1) u_i(t-1)] -> y_i(t), pooled over the experiments.
  FamilyFit Fit(const OptionValues& o, const IdentifyRequest& r) const override {
    const Dataset& d = r.data.estimation;
    const double pole_max = o.Number("toy-pole-max");
    ToyCoefficients c{Eigen::VectorXd(d.ny()), Eigen::VectorXd(d.ny())};
    for (int i = 0; i < d.ny(); ++i) {
      Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
      Eigen::Vector2d atb = Eigen::Vector2d::Zero();
      for (const auto& x : d.experiments())
        for (Eigen::Index t = 1; t < x.samples(); ++t) {
          const Eigen::Vector2d phi(x.y(t - 1, i), x.u(t - 1, i));
          ata += phi * phi.transpose();
          atb += phi * x.y(t, i);
        }
      const Eigen::Vector2d theta = ata.ldlt().solve(atb);
      c.a[i] = std::clamp(theta[0], -pole_max, pole_max);
      c.b[i] = theta[1];
    }
    FamilyFit out;
    out.model = std::make_unique<ToyModel>(c, d.sample_time_s(), d.inputs(), d.outputs());
    out.summary = {{"structure", "toy"}, {"a", std::vector<double>(c.a.data(), c.a.data() + 2)}};
    out.file_summary = out.summary;
    out.details = "toy first-order lag per output\n";
    return out;
  }
};

void RegisterToyOnce() {
  static const bool done = [] {
    RegisterModelFamily(std::make_shared<ToyFamily>());
    return true;
  }();
  (void)done;
}

// A known first-order plant, in the plant's channels (PWM in us -> rad/s).
RoleSplit ToyData(double a, double b) {
  const std::vector<Channel> in = {{"pwm_left", "us"}, {"pwm_right", "us"}};
  const std::vector<Channel> out = {{"omega_left", "rad/s"}, {"omega_right", "rad/s"}};
  RoleSplit s{Dataset(0.1, in, out), Dataset(0.1, in, out), {}};
  for (int e = 0; e < 3; ++e) {
    Experiment x;
    x.name = "step" + std::to_string(e);
    const int n = 400;
    x.u.resize(n, 2);
    x.y = Eigen::MatrixXd::Zero(n, 2);
    for (int t = 0; t < n; ++t) {
      x.u(t, 0) = ((t / 50 + e) % 3 - 1) * 8000.0;
      x.u(t, 1) = ((t / 70 + e) % 3 - 1) * 6000.0;
      if (t > 0)
        for (int i = 0; i < 2; ++i) x.y(t, i) = a * x.y(t - 1, i) + b * x.u(t - 1, i);
    }
    (e < 2 ? s.estimation : s.validation).Add(std::move(x));
  }
  return s;
}

TEST(Identify, AFamilyRegisteredInATestFitsValidatesSavesReloadsAndFlies) {
  RegisterToyOnce();
  const double a = 0.9, b = 8e-5;  // a steady state of 8e-4 rad/s per us: 8 rad/s at 10000 us
  IdentifyRequest r;
  r.options = {{"toy-pole-max", "0.99"}};  // implies the family
  r.data = ToyData(a, b);
  ASSERT_EQ(r.ResolvedFamily(), "toy");
  const IdentifyResult result = Identify(r);
  ASSERT_EQ(result.family, "toy");
  const auto& toy = dynamic_cast<const ToyModel&>(*result.model);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(toy.coefficients().a[i], a, 1e-9);
    EXPECT_NEAR(toy.coefficients().b[i], b, 1e-12);
  }
  ASSERT_TRUE(result.validation.has_value());
  for (const auto& o : result.validation->outputs) EXPECT_GT(o.fit_simulation_pct, 99.999);
  EXPECT_EQ(result.residuals_title, "residuals (validation)");

  const std::string path = test::TempPath("toy.json");
  result.Save(path);
  EXPECT_EQ(ModelFileStructure(path), "toy");
  const auto loaded = LoadIdentifiedModel(path);
  EXPECT_EQ(loaded->Describe(), result.model->Describe());
  const Experiment& x = r.data.validation.experiments()[0];
  EXPECT_EQ(loaded->Run(x).simulated, result.model->Run(x).simulated);
  EXPECT_EQ(loaded->Evaluate(r.data.validation).outputs[0].fit_simulation_pct,
            result.validation->outputs[0].fit_simulation_pct);

  // As a plant: the simulator flies a mission on it.
  SimOptions o;
  o.plant = ResolvePlantSpec(path);
  o.record = false;
  const SimResult flown = RunMission(BuiltinMission("obstacle-free"), o);
  EXPECT_NE(flown.plant_description.find("toy.json"), std::string::npos);
  EXPECT_GT(flown.metrics.steps, 10);
  EXPECT_NE(flown.metrics.termination, Termination::kPlantFault);
  EXPECT_TRUE(flown.metrics.success) << TerminationName(flown.metrics.termination);
}

TEST(Identify, TheRequestValidatesItsOptionsAgainstTheFamilies) {
  RegisterToyOnce();
  IdentifyRequest r;
  r.option_prefix = "--";
  std::string why;
  EXPECT_EQ(r.ResolvedFamily(), "auto");
  r.options = {{"structure", "cascaded-tanks"}, {"window", "64"}};
  EXPECT_EQ(r.ResolvedFamily(), "greybox");
  EXPECT_TRUE(r.IsValid(&why)) << why;
  r.options = {{"window", "64"}};
  EXPECT_EQ(r.ResolvedFamily(), "narx");
  r.options = {{"toy-pole-max", "0.9"}, {"units", "10"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_NE(why.find("different model families"), std::string::npos) << why;
  r.family = "toy";
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_EQ(why, "--units applies to --model narx, not --model toy");
  r.family = "arx";
  r.options = {{"degree", "2"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_EQ(why, "--degree applies to --model narx, not --model arx");
  r.family = "narx";
  r.options = {{"degree", "7"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_EQ(why, "--degree: 7 is outside 1 .. 5");
  r.options = {{"forgetting", "nan"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_NE(why.find("not a finite number"), std::string::npos) << why;
  r.options = {{"preset", "thesys"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_NE(why.find("--preset: 'thesys' is unknown"), std::string::npos) << why;
  r.options = {{"no-such-option", "1"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_EQ(why, "--no-such-option: not an identification option");
  r.family = "lstm";
  r.options.clear();
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_NE(why.find("'lstm' is not a model family"), std::string::npos) << why;
  r.family = "toy";
  r.options = {{"toy-pole-max", "1.5"}};
  EXPECT_FALSE(r.IsValid(&why));
  EXPECT_EQ(why, "--toy-pole-max: 1.5 is outside 0 .. 1");
}

TEST(Identify, AFamilyCannotRedeclareAnOptionWithAnotherType) {
  class Clash final : public ModelFamily {
   public:
    std::string name() const override { return "clash"; }
    std::string summary() const override { return ""; }
    std::vector<IdentifyOption> options() const override {
      return {IdentifyOption::Text("degree", "a text where narx has an integer")};
    }
    FamilyFit Fit(const OptionValues&, const IdentifyRequest&) const override { return {}; }
  };
  EXPECT_THROW(RegisterModelFamily(std::make_shared<Clash>()), InputError);
  EXPECT_THROW(RegisterModelFamily(ModelFamilyNamed("narx", "test")), InputError);
}

}  // namespace
}  // namespace ugv

namespace ugv {
namespace {

TEST(NarxFitOptions, ValidatesItselfNamingTheSetting) {
  NarxFitOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.holdout_fraction = 1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "the hold-out fraction must be in (0, 1)");
  o = {};
  o.units = {10, 5000};
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "units: 5000 is outside 0 .. 2000");
  o = {};
  o.polynomial.forgetting = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "forgetting factor: 0 is outside (0, 1]");
  o = {};
  o.threads = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
  // FitNarx refuses what IsValid refuses, before any work.
  Dataset d(1.0, {{"u", ""}}, {{"y", ""}});
  Experiment x;
  x.name = "e";
  x.u = Eigen::MatrixXd::Random(50, 1);
  x.y = Eigen::MatrixXd::Random(50, 1);
  d.Add(std::move(x));
  o = {};
  o.windows = {-4};
  EXPECT_THROW(FitNarx(d, NarxOrders::Uniform(1, 1, 1, 1, 1), o), InputError);
}

}  // namespace
}  // namespace ugv

namespace ugv {
namespace {

OutputMetrics Output(const std::string& name, double rmse_simulation, bool stable = true) {
  OutputMetrics o;
  o.name = name;
  o.rmse_simulation = rmse_simulation;
  o.stable_free_run = stable;
  return o;
}

TEST(Generalisation, TheHeldOutOverEstimationFreeRunErrorIsReportedAndWarnedAboveTwo) {
  DatasetMetrics est, val;
  est.outputs = {Output("a", 0.5), Output("b", 1.0), Output("c", 0.0), Output("d", 1.0)};
  val.outputs = {Output("a", 0.6), Output("b", 3.0), Output("c", 0.1), Output("d", 9.0, false)};
  const std::vector<double> r = FreeRunErrorRatios(est, val);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r[0], 1.2, 1e-12);
  EXPECT_NEAR(r[1], 3.0, 1e-12);
  EXPECT_TRUE(std::isinf(r[2]));  // an exact estimation free run, an inexact held-out one
  EXPECT_TRUE(std::isnan(r[3]));  // a diverged run has its own warning
  const std::vector<std::string> w = GeneralisationWarnings(est, val);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0],
            "output 'b': the free-run RMSE on the validation data is 3 times the one on the "
            "estimation data (more than 2): the model fits its own excitation better than the "
            "system");
  EXPECT_NE(w[1].find("output 'c'"), std::string::npos);
}

TEST(Generalisation, IdentifyReportsTheRatioOfItsValidationData) {
  RegisterToyOnce();
  IdentifyRequest r;
  r.family = "toy";
  r.data = ToyData(0.9, 8e-5);
  // Validation from another plant: the model fits its estimation data only.
  RoleSplit other = ToyData(0.5, 8e-5);
  r.data.validation = std::move(other.validation);
  const IdentifyResult fit = Identify(r);
  ASSERT_EQ(fit.free_run_error_ratio.size(), 2u);
  EXPECT_GT(fit.free_run_error_ratio[0], kGeneralisationWarnRatio);
  EXPECT_EQ(GeneralisationWarnings(fit.estimation, *fit.validation).size(), 2u);
  EXPECT_TRUE(fit.ReportJson()["free_run_error_ratio"].is_array());
  EXPECT_NE(fit.ReportText().find("free-run RMSE, validation / estimation"), std::string::npos);
}

}  // namespace
}  // namespace ugv
