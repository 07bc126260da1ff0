// ugv tune's core: bounds files, the campaign cost, CMA-ES, the settings file.

#include <gtest/gtest.h>

#include <filesystem>
#include <atomic>
#include <fstream>
#include <limits>

#include "ugv/core/error.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/tuning.h"
#include "test_temp.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const fs::path p = ugv::test::TempPath(name);
  std::ofstream(p) << text;
  return p.string();
}

// The start point the CLI uses: the controller's and the APF's defaults, then overrides.
GncSettings Start(const std::string& controller, const ControllerSettings& c = {},
                  const ControllerSettings& apf = {}) {
  GncSettings s;
  s.controller = controller;
  s.controller_settings = MakeController(controller, c)->Settings();
  s.apf = ApfSettings(WithApfSettings(ApfParams{}, apf, "test"));
  return s;
}

std::string ErrorOf(const std::string& yaml, const GncSettings& start = Start("smc")) {
  try {
    LoadTuneSpace(WriteTemp("bounds.yaml", yaml), start);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A small seeded problem: the obstacle-free mission on the twin, 2 uncertainty draws,
// smc tuned in its speed and the APF's speed reference from a deliberately slow start.
struct SmallProblem {
  TuneSpace space;
  TuneCampaign campaign;
  TuneOptions options;
  SmallProblem() {
    const std::string bounds = WriteTemp("small_bounds.yaml", R"(version: 1
controllers:
  smc: {p1: {lo: 0.05, hi: 5.0, log: true}, q1: {lo: 0.05, hi: 5.0, log: true}}
apf: {v_max_m_s: {lo: 0.1, hi: 0.6}, theta_rad: {lo: 0.2, hi: 2.0}}
)");
    space = LoadTuneSpace(bounds, Start("smc", {{"p1", 0.1}}, {{"v_max_m_s", 0.12}}));
    campaign.missions = ResolveMissionSet("obstacle-free");
    campaign.plants = {ResolvePlantSpec("twin")};
    campaign.runs = 2;
    campaign.seed = 3;
    options.generations = 3;
    options.population = 6;
    options.seed = 7;
  }
};

TEST(TuneBounds, BundledFileLoadsForEveryControllerItNames) {
  for (const char* c : {"smc", "smc-listing", "pid", "smc-robust"}) {
    const TuneSpace s = LoadTuneSpace(std::string(UGV_SOURCE_DIR) + "/config/tune.yaml", Start(c));
    EXPECT_GE(s.parameters.size(), 7u + 6u) << c;  // the 7 APF gains and the controller's
  }
}

TEST(TuneBounds, UnknownSettingIsNamed) {
  EXPECT_NE(ErrorOf("version: 1\ncontrollers: {smc: {q9: {lo: 0, hi: 1}}}\n")
                .find("unknown setting 'q9'"),
            std::string::npos);
}

TEST(TuneBounds, UnknownApfParameterIsNamed) {
  EXPECT_NE(ErrorOf("version: 1\ncontrollers: {smc: {}}\napf: {kk: {lo: 0, hi: 1}}\n")
                .find("unknown APF parameter 'kk'"),
            std::string::npos);
}

TEST(TuneBounds, UnknownKeyOfAnEntryIsNamed) {
  EXPECT_NE(ErrorOf("version: 1\ncontrollers: {smc: {q1: {lo: 0.1, hi: 1, high: 2}}}\n")
                .find("high"),
            std::string::npos);
}

TEST(TuneBounds, LoAboveHiIsRefused) {
  const std::string e = ErrorOf("version: 1\ncontrollers: {smc: {q1: {lo: 2, hi: 1}}}\n");
  EXPECT_NE(e.find("q1"), std::string::npos) << e;
  EXPECT_NE(e.find("lo = 2 > hi = 1"), std::string::npos) << e;
}

TEST(TuneBounds, StartOutsideTheBoundsIsRefused) {
  // smc's default q1 is 0.9.
  const std::string e = ErrorOf("version: 1\ncontrollers: {smc: {q1: {lo: 1, hi: 2}}}\n");
  EXPECT_NE(e.find("start value 0.9 is outside"), std::string::npos) << e;
}

TEST(TuneBounds, ABoundTheControllerRefusesIsNamed) {
  // eps1 must lie in (0, 1).
  const std::string e = ErrorOf("version: 1\ncontrollers: {smc: {eps1: {lo: 0.1, hi: 1.5}}}\n");
  EXPECT_NE(e.find("eps1"), std::string::npos) << e;
  EXPECT_NE(e.find("bound 1.5 refused"), std::string::npos) << e;
}

TEST(TuneBounds, AControllerWithoutBoundsListsItsSettings) {
  const std::string e =
      ErrorOf("version: 1\ncontrollers: {smc: {q1: {lo: 0.1, hi: 1}}}\n", Start("pid"));
  EXPECT_NE(e.find("no bounds for controller 'pid'"), std::string::npos) << e;
  EXPECT_NE(e.find("heading_kp"), std::string::npos) << e;
}

TEST(TuneBounds, LogScaleRoundTrips) {
  TuneParameter p;
  p.lo = 0.01;
  p.hi = 10.0;
  p.log = true;
  EXPECT_NEAR(p.FromUnit(0.5), 0.31622776601683794, 1e-12);
  EXPECT_NEAR(p.ToUnit(p.FromUnit(0.3)), 0.3, 1e-12);
}

TEST(Tune, ImprovesADeliberatelyBadStart) {
  const SmallProblem p;
  const TuneResult r = Tune(p.space, p.campaign, p.options, {});
  EXPECT_EQ(r.generations, 3);
  EXPECT_EQ(r.evaluations, 4 * 6);
  // A start at 0.12 m/s takes ~ 8 s for the 1 m run; the tuned speed at least halves the
  // time term (0.1 s/m each second) and so J by more than 0.3.
  EXPECT_LT(r.best_cost, r.start_cost - 0.3) << r.start_cost << " -> " << r.best_cost;
  EXPECT_GT(r.best.apf.at("v_max_m_s"), 0.2);
  // The best is what the campaign says it costs.
  EXPECT_DOUBLE_EQ(EvaluateCampaign(r.best, p.campaign, p.space.weights, {}).cost, r.best_cost);
}

TEST(Tune, SameSeedSameResultWhateverTheThreads) {
  const SmallProblem p;
  TuneExecution one, two;
  one.threads = 1;
  two.threads = 2;
  const TuneResult a = Tune(p.space, p.campaign, p.options, one);
  const TuneResult b = Tune(p.space, p.campaign, p.options, two);
  EXPECT_EQ(a.best.controller_settings, b.best.controller_settings);
  EXPECT_EQ(a.best.apf, b.best.apf);
  EXPECT_EQ(a.best_cost, b.best_cost);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t i = 0; i < a.history.size(); ++i)
    EXPECT_EQ(a.history[i].generation_mean, b.history[i].generation_mean) << i;
}

TEST(Tune, EndsWhenCmaEsConverges) {
  SmallProblem p;
  p.campaign.plants = {DefaultPlantSpec()};  // the NARX model: ~10x faster than the twin
  p.campaign.runs = 1;
  p.options.generations = 100000;
  const TuneResult r = Tune(p.space, p.campaign, p.options, {});
  EXPECT_LT(r.generations, 100000);
  EXPECT_NE(r.termination.find("converged"), std::string::npos) << r.termination;
  EXPECT_EQ(r.evaluations, 6 * (r.generations + 1));  // every reported generation was evaluated
}

TEST(EvaluateCampaign, SharesCombinedEqualOneProcess) {
  SmallProblem p;
  p.campaign.missions = ResolveMissionSet("obstacle-free, real");
  p.campaign.runs = 3;
  const GncSettings s = p.space.start;
  const CampaignCost whole = EvaluateCampaign(s, p.campaign, p.space.weights, {});
  // Two processes in one: the second block's values are added to the first's, as an
  // MPI_Allreduce(SUM) over two ranks does.
  std::vector<double> second;
  TuneExecution rank1;
  rank1.share = {1, 2};
  rank1.combine = [&](std::vector<double>& v) { second = v; };
  EvaluateCampaign(s, p.campaign, p.space.weights, rank1);
  TuneExecution rank0;
  rank0.share = {0, 2};
  rank0.combine = [&](std::vector<double>& v) {
    ASSERT_EQ(v.size(), second.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] += second[i];
  };
  const CampaignCost split = EvaluateCampaign(s, p.campaign, p.space.weights, rank0);
  EXPECT_EQ(split.cost, whole.cost);
  EXPECT_EQ(split.success_rate, whole.success_rate);
  EXPECT_FALSE(split.interrupted);
  EXPECT_EQ(whole.runs, 6);
}

TEST(EvaluateCampaign, TwoPlantsCostTheMeanOfEachWithTheSameDraws) {
  SmallProblem p;
  p.campaign.missions = ResolveMissionSet("obstacle-free, real");
  p.campaign.runs = 2;
  const GncSettings s = p.space.start;
  TuneCampaign narx = p.campaign, twin = p.campaign, both = p.campaign;
  narx.plants = {DefaultPlantSpec()};
  both.plants = {DefaultPlantSpec(), ResolvePlantSpec("twin")};
  const CampaignCost a = EvaluateCampaign(s, narx, p.space.weights, {});
  const CampaignCost b = EvaluateCampaign(s, twin, p.space.weights, {});
  const CampaignCost ab = EvaluateCampaign(s, both, p.space.weights, {});
  EXPECT_EQ(ab.runs, a.runs + b.runs);
  EXPECT_NEAR(ab.cost, 0.5 * (a.cost + b.cost), 1e-12);
  EXPECT_NEAR(ab.success_rate, 0.5 * (a.success_rate + b.success_rate), 1e-12);
  EXPECT_NE(a.cost, b.cost);  // the plants differ, so the list is not one plant twice
  both.plants.clear();
  EXPECT_THROW(EvaluateCampaign(s, both, p.space.weights, {}), InputError);
}

TEST(EvaluateCampaign, AStopMarksTheCostInterrupted) {
  const SmallProblem p;
  const std::atomic<bool> stop{true};
  TuneExecution x;
  x.stop = &stop;
  EXPECT_TRUE(EvaluateCampaign(p.space.start, p.campaign, p.space.weights, x).interrupted);
}

TEST(RunCost, FailureCostsThePenaltyAndTheTimeout) {
  const Mission m = BuiltinMission("obstacle-free");  // 1 m, 30 s timeout
  SimMetrics failed;
  failed.success = false;
  failed.min_clearance_m = std::numeric_limits<double>::infinity();
  TuneCostWeights w;
  EXPECT_DOUBLE_EQ(RunCost(failed, m, w), w.failure + w.time_s_per_m * 30.0);
}

TEST(GncSettings, FileRoundTripsAndAppliesToAMission) {
  GncSettings s;
  s.controller = "pid";
  s.controller_settings = {{"heading_kp", 0.5}, {"speed_ki", 0.1 + 0.2}};
  s.apf = {{"v_max_m_s", 0.3}, {"rho0_m", 1.1}};
  const std::string path = WriteTemp("settings.yaml", GncSettingsToYaml(s, "made by a test\nline 2"));
  const GncSettings back = LoadGncSettings(path);
  EXPECT_EQ(back.controller, "pid");
  EXPECT_EQ(back.controller_settings, s.controller_settings);  // exact: shortest round-trip digits
  EXPECT_EQ(back.apf, s.apf);
  const Mission m = ApplyGncSettings(BuiltinMission("obstacles"), back, path);
  EXPECT_EQ(m.apf.v_max_m_s, 0.3);
  EXPECT_EQ(m.apf.eta, ApfParams{}.eta);  // not in the file: the mission's
  EXPECT_EQ(m.controller_settings.at("pid").at("heading_kp"), 0.5);
}

TEST(GncSettings, BadFilesAreRefusedNamingTheProblem) {
  auto error = [](const std::string& yaml) {
    try {
      LoadGncSettings(WriteTemp("bad_settings.yaml", yaml));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("version: 1\ncontroller: nope\n").find("nope"), std::string::npos);
  EXPECT_NE(error("version: 1\ncontroller: smc\ncontroller_settings: {zz: 1}\n").find("zz"),
            std::string::npos);
  EXPECT_NE(error("version: 1\ncontroller: smc\napf: {k_att: -1}\n").find("k_att"),
            std::string::npos);
  EXPECT_NE(error("version: 1\ncontroller: smc\nextra: 1\n").find("extra"), std::string::npos);
}

}  // namespace
}  // namespace ugv
