// The nonlinearity registry: a family defined and registered here, in the
// test binary (its own code plus one registration line), is fitted, written,
// read back and simulated by name like the built-in ones.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sysid/sysid_test_util.h"
#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/narx/network_init.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"

namespace ugv {
namespace {

/// F(x) = d + sum_c L_c xq_c + sum_c k_c xq_c^3,  xq = (x - r) Q;  theta = [d, L (q), k (q)].
class CubicMap final : public Nonlinearity {
 public:
  CubicMap(RegressorProjection p, Eigen::VectorXd theta)
      : Nonlinearity(std::move(p), std::move(theta)) {
    UGV_DEMAND(theta_.size() == 1 + 2 * projection_.dim());
  }
  std::string type() const override { return "cubic"; }
  std::string Describe() const override { return "cubic"; }
  std::unique_ptr<Nonlinearity> Clone() const override { return std::make_unique<CubicMap>(*this); }
  double Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const override {
    const int q = projection_.dim();
    double xq[256], dxq[256];
    Project(x, xq);
    double y = theta[0];
    for (int c = 0; c < q; ++c) {
      y += theta[1 + c] * xq[c] + theta[1 + q + c] * xq[c] * xq[c] * xq[c];
      dxq[c] = theta[1 + c] + 3.0 * theta[1 + q + c] * xq[c] * xq[c];
      if (dtheta) {
        dtheta[1 + c] = xq[c];
        dtheta[1 + q + c] = xq[c] * xq[c] * xq[c];
      }
    }
    if (dtheta) dtheta[0] = 1.0;
    if (dx) BackProject(dxq, dx);
    return y;
  }
  using Nonlinearity::Evaluate;
  void Rescale(const RegressorScaling& s) override {
    FoldIntoProjection(s);
    ScaleLinearOutput(s, projection_.dim(),
                      1);  // the cubic coefficients are units of one parameter
  }
  nlohmann::json ToJson() const override {
    const int q = projection_.dim();
    nlohmann::json j = ProjectionJson();
    j["type"] = "cubic";
    j["offset"] = theta_[0];
    j["linear"] = ugv::ToJson(Eigen::VectorXd(theta_.segment(1, q)));
    j["cubic"] = ugv::ToJson(Eigen::VectorXd(theta_.tail(q)));
    return j;
  }
};

class CubicKind final : public NonlinearityKind {
 public:
  std::string name() const override { return "cubic"; }
  std::string summary() const override { return "d + x L + x^3 k (a test family)"; }
  std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                         const std::string& where) const override {
    RegressorProjection p = ProjectionFromJson(j, where);
    const int q = p.dim();
    Eigen::VectorXd theta(1 + 2 * q);
    theta[0] = JsonNumber(j, "offset", where);
    theta.segment(1, q) = JsonVector(JsonField(j, "linear", where), where + ".linear", q);
    theta.tail(q) = JsonVector(JsonField(j, "cubic", where), where + ".cubic", q);
    return std::make_unique<CubicMap>(std::move(p), std::move(theta));
  }
  OutputFit Fit(const OutputFitProblem& p) const override {
    const Eigen::MatrixXd& X = p.data.X;
    Eigen::MatrixXd A(X.rows(), 1 + 2 * X.cols());
    A.col(0).setOnes();
    A.middleCols(1, X.cols()) = X;
    A.rightCols(X.cols()) = X.array().cube().matrix();
    OutputFit out;
    out.map = std::make_unique<CubicMap>(RegressorProjection::Identity(static_cast<int>(X.cols())),
                                         SolveLeastSquares(A, p.data.y, p.what));
    out.initial = out.map->Clone();
    return out;
  }
  Eigen::Index ParameterCount(int regressors, int) const override { return 1 + 2 * regressors; }
};

// The one registration line.
const bool kCubicRegistered = (RegisterNonlinearity(std::make_unique<CubicKind>()), true);

Dataset CubicData(std::uint64_t seed) {
  return test::MakeDataset(
      2, 400, 1, 1, seed, 1.0,
      [](const auto& u, const auto& y, auto t) {
        Eigen::VectorXd next(1);
        const double v = u(t - 1, 0);
        next(0) = 0.5 * y(t - 1, 0) + v - 0.4 * v * v * v + 0.2;
        return next;
      },
      1);  // from the first sample on: every regressor row follows the system
}

TEST(NonlinearityRegistry, ListsTheBuiltInFamiliesFirstThenRegisteredOnes) {
  ASSERT_TRUE(kCubicRegistered);
  std::vector<std::string> names;
  for (NonlinearityType t : AllNonlinearityTypes()) names.push_back(ToString(t));
  EXPECT_THAT(names,
              ::testing::ElementsAre("wavenet", "sigmoidnet", "linear", "polynomial", "cubic"));
  EXPECT_EQ(NonlinearityTypeList(), "wavenet, sigmoidnet, linear, polynomial, cubic");
  for (NonlinearityType t : AllNonlinearityTypes()) {
    EXPECT_EQ(ParseNonlinearityType(ToString(t)), t);
    EXPECT_EQ(KindOf(t).name(), ToString(t));
    EXPECT_FALSE(KindOf(t).summary().empty());
  }
  EXPECT_EQ(ParseNonlinearityType("polynomial"), NonlinearityType::kPolynomial);
  EXPECT_EQ(FindNonlinearityKind("no-such"), nullptr);
}

TEST(NonlinearityRegistry, UnknownNamesAndDuplicatesAreInputErrors) {
  try {
    ParseNonlinearityType("quartic", "family");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("family: 'quartic' is not one of wavenet, "
                                               "sigmoidnet, linear, polynomial, cubic"));
  }
  EXPECT_THROW(RegisterNonlinearity(std::make_unique<CubicKind>()), InputError);
  nlohmann::json j = {{"type", "quartic"}};
  EXPECT_THAT(
      [&] { NonlinearityFromJson(j, "m.json"); },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("unknown nonlinearity 'quartic'")));
}

TEST(NonlinearityRegistry, ARegisteredFamilyIsFittedSavedLoadedAndSimulatedByName) {
  const Dataset est = CubicData(3), val = CubicData(4);
  const NarxOrders orders = NarxOrders::Uniform(1, 1, 1, 1, 1);
  NarxFitOptions o;
  o.nonlinearity = ParseNonlinearityType("cubic");
  o.units = {7};  // a family without units ignores them
  FitSummary summary;
  const NarxModel m = FitNarx(est, orders, o, &summary);
  EXPECT_EQ(m.map(0).type(), "cubic");
  EXPECT_EQ(summary.units, std::vector<int>{0});
  const double cubic_fit = EvaluateModel(m, val).outputs[0].fit_simulation_pct;
  EXPECT_GT(cubic_fit, 99.0);  // the data is a noise-free cubic system
  o.nonlinearity = NonlinearityType::kLinear;
  EXPECT_LT(EvaluateModel(FitNarx(est, orders, o), val).outputs[0].fit_simulation_pct, cubic_fit);

  // The model file keeps the family's own JSON and reads back to the same model.
  const std::string path = ugv::test::TempPath("cubic_model.json");
  SaveModel(path, m, {{"test", "registry"}});
  const NarxModel back = LoadModel(path);
  EXPECT_EQ(back.map(0).type(), "cubic");
  EXPECT_EQ(ModelToJson(back), ModelToJson(m));
  const Experiment& e = val.experiments()[0];
  EXPECT_EQ(back.Simulate(e.u, e.y.topRows(1)), m.Simulate(e.u, e.y.topRows(1)));

  // The generic refinement (focus simulation) works on it through its derivatives.
  o.nonlinearity = ParseNonlinearityType("cubic");
  o.focus = Focus::kSimulation;
  o.max_iterations = 3;
  EXPECT_GT(EvaluateModel(FitNarx(est, orders, o), val).outputs[0].fit_simulation_pct, 99.0);
}

}  // namespace
}  // namespace ugv
