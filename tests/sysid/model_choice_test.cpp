// The automatic choice between families (model_choice.h): held-out blocks,
// a candidate that only fits its own excitation, the simplest within the
// spread, refusals.

#include "ugv/sysid/model_choice.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/metrics/metrics.h"

namespace ugv {
namespace {

/// A static model y = f(u) for tests: `gain` u + `offset`, or, memorising,
/// the outputs of the experiments it was fitted on (matched by their inputs)
/// and the fitted mean elsewhere.
class ToyModel final : public IdentifiedModel {
 public:
  ToyModel(const Dataset& fit, int parameters, bool memorise, bool offset)
      : d_(fit), parameters_(parameters), memorise_(memorise) {
    double su = 0, sy = 0, suu = 0, suy = 0, n = 0;
    for (const Experiment& e : fit.experiments())
      for (Eigen::Index t = 0; t < e.samples(); ++t)
        su += e.u(t, 0), sy += e.y(t, 0), suu += e.u(t, 0) * e.u(t, 0),
            suy += e.u(t, 0) * e.y(t, 0), n += 1;
    mean_ = sy / n;
    gain_ = offset ? (suy - su * sy / n) / (suu - su * su / n) : suy / suu;
    offset_ = offset ? mean_ - gain_ * su / n : 0.0;
  }
  std::unique_ptr<IdentifiedModel> Clone() const override {
    return std::make_unique<ToyModel>(*this);
  }
  std::string structure() const override { return "toy"; }
  std::string Describe() const override { return "toy"; }
  int num_parameters() const override { return parameters_; }
  double sample_time_s() const override { return d_.sample_time_s(); }
  const std::vector<Channel>& inputs() const override { return d_.inputs(); }
  const std::vector<Channel>& outputs() const override { return d_.outputs(); }
  Eigen::Index initial_samples() const override { return 0; }
  ModelRuns Run(const Experiment& x) const override {
    Eigen::MatrixXd y = (gain_ * x.u.array() + offset_).matrix();
    if (memorise_) {
      y.setConstant(mean_);
      for (const Experiment& e : d_.experiments())
        if (e.u.rows() == x.u.rows() && e.u == x.u) y = e.y;
    }
    return {y, y};
  }
  DatasetMetrics Evaluate(const Dataset& data, EvaluationStart) const override {
    std::vector<Eigen::MatrixXd> runs;
    for (const Experiment& e : data.experiments()) runs.push_back(Run(e).simulated);
    return ScoreRuns(data, runs, runs, &runs, 0, OutputEnvelope::Around(data), parameters_);
  }
  std::vector<ResidualSegment> ResidualSegments(const Dataset&, EvaluationStart) const override {
    return {};
  }
  nlohmann::json ToJson(const nlohmann::json&) const override { return {}; }
  std::unique_ptr<PlantModel> MakePlant() const override { return nullptr; }

 private:
  Dataset d_;
  int parameters_;
  bool memorise_;
  double gain_ = 0, offset_ = 0, mean_ = 0;
};

/// y = 2 u + noise, in `experiments` experiments of `n` samples.
Dataset Static(int experiments, Eigen::Index n, double noise = 0.05) {
  Rng rng(4);
  Dataset d(1.0, {{"u", ""}}, {{"y", ""}});
  for (int k = 0; k < experiments; ++k) {
    Experiment e{fmt::format("e{}", k), Eigen::MatrixXd(n, 1), Eigen::MatrixXd(n, 1), 0, ""};
    for (Eigen::Index t = 0; t < n; ++t)
      e.u(t, 0) = rng.Uniform(-1, 1), e.y(t, 0) = 2.0 * e.u(t, 0) + noise * rng.Normal();
    d.Add(std::move(e));
  }
  return d;
}

ModelCandidate Toy(const std::string& name, int parameters, bool memorise, bool offset,
                   double search = NAN) {
  return {name, name, search, [=](const Dataset& d) -> std::unique_ptr<IdentifiedModel> {
            return std::make_unique<ToyModel>(d, parameters, memorise, offset);
          }};
}

TEST(HeldOutBlocks, WholeExperimentsWhenThereAreSeveral) {
  const HeldOutBlocks b = MakeHeldOutBlocks(Static(4, 200), 3, 100);
  EXPECT_EQ(b.kind, "experiments");
  ASSERT_EQ(b.held.size(), 3u);
  EXPECT_EQ(b.names[0], "e0,e3");
  EXPECT_EQ(b.held[0].experiments().size(), 2u);
  EXPECT_EQ(b.fit[0].experiments().size(), 2u);
  EXPECT_EQ(b.held[1].experiments()[0].name, "e1");
}

TEST(HeldOutBlocks, ContiguousFoldsOfOneRecordElseATail) {
  const HeldOutBlocks b = MakeHeldOutBlocks(Static(1, 900), 3, 100);
  EXPECT_EQ(b.kind, "contiguous folds");
  ASSERT_EQ(b.held.size(), 3u);
  EXPECT_EQ(b.held[1].TotalSamples(), 300);
  EXPECT_EQ(b.fit[1].experiments().size(), 2u);  // before and after the middle fold
  EXPECT_EQ(b.fit[1].TotalSamples(), 600);
  EXPECT_EQ(b.fit[0].experiments().size(), 1u);
  EXPECT_EQ(MakeHeldOutBlocks(Static(1, 250), 3, 100).held.size(), 2u);  // folds of 125
  const HeldOutBlocks t = MakeHeldOutBlocks(Static(1, 150), 3, 100);
  EXPECT_EQ(t.kind, "tail");
  EXPECT_EQ(t.held[0].TotalSamples(), 38);
}

TEST(ModelChoice, RefusesACandidateThatOnlyFitsItsOwnExcitation) {
  // The memoriser is exact on what it was fitted on (its own search would
  // score it 100 %) and poor anywhere else.
  const HeldOutBlocks b = MakeHeldOutBlocks(Static(3, 300), 3, 100);
  const ModelChoiceResult r = ChooseModel(
      {Toy("memoriser", 900, true, false, 100.0), Toy("gain", 1, false, false, 95.0)}, b);
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[static_cast<std::size_t>(r.chosen)].family, "gain");
  EXPECT_LT(r.rows[0].score, 1.0);    // the mean is no model
  EXPECT_GT(r.rows[0].ratio, 100.0);  // exact on its own data
  EXPECT_GT(r.rows[1].score, 95.0);
  EXPECT_LT(r.rows[1].ratio, 1.5);
}

TEST(ModelChoice, PrefersTheSimplerWhenTheGapIsWithinTwoStandardErrors) {
  const HeldOutBlocks b = MakeHeldOutBlocks(Static(1, 900, 0.3), 3, 100);
  const ModelChoiceResult r =
      ChooseModel({Toy("gain+offset", 2, false, true), Toy("gain", 1, false, false)}, b);
  // The offset is zero: both score alike, block by block.
  EXPECT_NEAR(r.rows[0].score, r.rows[1].score, r.rows[0].spread + r.rows[1].spread);
  EXPECT_EQ(r.rows[static_cast<std::size_t>(r.chosen)].family, "gain");
  const CandidateScore& other = r.rows[static_cast<std::size_t>(1 - r.reference)];
  EXPECT_LE(other.gap, 2.0 * other.gap_se);
  EXPECT_EQ(r.rows[static_cast<std::size_t>(r.reference)].gap, 0.0);
  EXPECT_GT(r.rows[0].spread, 0.0);
  const nlohmann::json j = ModelChoiceJson(r);
  EXPECT_EQ(j["blocks"], "contiguous folds");
  EXPECT_EQ(j["candidates"][1]["chosen"], true);
  EXPECT_EQ(j["candidates"][0]["block_fit_pct"].size(), 3u);
  EXPECT_NE(FormatModelChoice(r).find("<- chosen"), std::string::npos);
}

TEST(ModelChoice, AFailingCandidateIsRefusedAndNoneBoundedIsAnError) {
  const HeldOutBlocks b = MakeHeldOutBlocks(Static(1, 900), 3, 100);
  const ModelCandidate failing{"failing", "f", NAN,
                               [](const Dataset&) -> std::unique_ptr<IdentifiedModel> {
                                 throw InputError("cannot fit this");
                               }};
  const ModelChoiceResult r = ChooseModel({failing, Toy("gain", 1, false, false)}, b);
  EXPECT_EQ(r.rows[0].refused, "cannot fit this");
  EXPECT_EQ(r.chosen, 1);
  try {
    ChooseModel({failing}, b);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot fit this"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ugv
