// ugv tune's core: bounds files, the campaign cost, CMA-ES, the settings file.

#include "ugv/sim/tuning.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <limits>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/montecarlo.h"

namespace ugv {
namespace {

namespace fs = std::filesystem;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const fs::path p = ugv::test::TempPath(name);
  std::ofstream(p) << text;
  return p.string();
}

// The start point the CLI uses: the controller's and the APF's defaults, then overrides.
GncConfig Start(const std::string& controller, const ControllerSettings& c = {},
                const ControllerSettings& apf = {}) {
  return {ResolveController(controller, c), WithApfSettings(ApfParams{}, apf, "test")};
}

std::string ErrorOf(const std::string& yaml, const GncConfig& start = Start("smc")) {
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
table_bounds: false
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

// What config/tune.yaml held before the parameter tables carried the tuning bounds.
constexpr const char* kFormerTuneYaml = R"(version: 1
table_bounds: false
cost: {failure: 10.0, time_s_per_m: 0.1, cross_track_m: 0.5, clearance_m: 2.0,
       safe_clearance_m: 0.35, effort: 0.1, chattering: 2.0}
controllers:
  smc:
    q1: {lo: 0.05, hi: 5.0, log: true}
    p1: {lo: 0.05, hi: 5.0, log: true}
    eps1: {lo: 0.02, hi: 0.98}
    q2: {lo: 0.001, hi: 1.0, log: true}
    p2: {lo: 0.05, hi: 5.0, log: true}
    eps2: {lo: 0.02, hi: 0.98}
  smc-listing:
    q1: {lo: 0.05, hi: 5.0, log: true}
    p1: {lo: 0.05, hi: 5.0, log: true}
    eps1: {lo: 0.02, hi: 0.98}
    q2: {lo: 0.001, hi: 1.0, log: true}
    p2: {lo: 0.05, hi: 5.0, log: true}
    eps2: {lo: 0.02, hi: 0.98}
  smc-robust:
    q1: {lo: 0.1, hi: 5.0, log: true}
    p1: {lo: 0.005, hi: 0.5, log: true}
    eps1: {lo: 0.01, hi: 0.5, log: true}
    q2: {lo: 0.1, hi: 5.0, log: true}
    p2: {lo: 0.05, hi: 2.0, log: true}
    eps2: {lo: 0.05, hi: 1.0, log: true}
    k_y: {lo: 1.0, hi: 40.0, log: true}
    v_ref_scale: {lo: 0.2, hi: 1.0}
    v_max_m_s: {lo: 0.15, hi: 0.5}
    omega_max_rad_s: {lo: 0.5, hi: 3.0}
    lead_max_m: {lo: 0.1, hi: 1.0}
    turn_gain: {lo: 0.5, hi: 5.0, log: true}
    turn_rate_max_rad_s: {lo: 0.4, hi: 2.5}
    track_kp: {lo: 0.05, hi: 2.0, log: true}
    track_ki: {lo: 0.3, hi: 10.0, log: true}
  pid:
    k_ff: {lo: 0.5, hi: 1.5}
    speed_kp: {lo: 0.05, hi: 5.0, log: true}
    speed_ki: {lo: 0.01, hi: 5.0, log: true}
    speed_kd: {lo: 0.0, hi: 0.5}
    heading_kp: {lo: 0.05, hi: 5.0, log: true}
    heading_ki: {lo: 0.001, hi: 1.0, log: true}
    heading_kd: {lo: 0.0, hi: 0.5}
apf:
  k_att: {lo: 0.2, hi: 5.0, log: true}
  d_m: {lo: 0.2, hi: 3.0}
  eta: {lo: 0.01, hi: 2.0, log: true}
  rho0_m: {lo: 0.3, hi: 2.0}
  v_max_m_s: {lo: 0.15, hi: 0.6}
  theta_rad: {lo: 0.2, hi: 2.0}
  h: {lo: 1.0, hi: 6.0}
)";

void ExpectSameSpace(const TuneSpace& a, const TuneSpace& b, const std::string& what) {
  ASSERT_EQ(a.parameters.size(), b.parameters.size()) << what;
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    const TuneParameter &x = a.parameters[i], &y = b.parameters[i];
    EXPECT_EQ(x.name, y.name) << what << " " << i;
    EXPECT_EQ(x.apf, y.apf) << what << " " << x.name;
    EXPECT_EQ(x.index, y.index) << what << " " << x.name;
    EXPECT_EQ(x.lo, y.lo) << what << " " << x.name;
    EXPECT_EQ(x.hi, y.hi) << what << " " << x.name;
    EXPECT_EQ(x.log, y.log) << what << " " << x.name;
    EXPECT_EQ(x.start, y.start) << what << " " << x.name;
  }
}

TEST(TuneBounds, TheTablesGiveEveryControllerTheFormerTuneYamlSpaceInItsOrder) {
  // The tuning vector (names, order, bounds, scales, start values) is what
  // config/tune.yaml gave, so CMA-ES draws and tuning results stay the same.
  const std::string former = WriteTemp("former_tune.yaml", kFormerTuneYaml);
  for (const char* c : {"smc", "smc-listing", "pid", "smc-robust"}) {
    const TuneSpace tables = DefaultTuneSpace(Start(c));
    EXPECT_GE(tables.parameters.size(), 7u + 6u) << c;  // the 7 APF gains and the controller's
    ExpectSameSpace(tables, LoadTuneSpace(former, Start(c)), c);
  }
}

TEST(TuneBounds, AFileReplacesAddsAndFixesParametersOverTheTables) {
  const std::string path = WriteTemp("override_bounds.yaml", R"(version: 1
controllers:
  pid: {speed_kp: {lo: 0.1, hi: 2}, omega_max: {lo: 0.05, hi: 0.35}, heading_kd: fixed}
apf: {h: fixed, min_distance_m: {lo: 0.01, hi: 0.05}}
cost: {safe_clearance_m: 0.45}
)");
  const TuneSpace s = LoadTuneSpace(path, Start("pid"));
  std::vector<std::string> names;
  for (const TuneParameter& p : s.parameters) names.push_back(p.name);
  // Replaced where it stands, added after the controller's (before the APF's) or at the end,
  // fixed ones left out.
  EXPECT_EQ(names,
            (std::vector<std::string>{"k_ff", "speed_kp", "speed_ki", "speed_kd", "heading_kp",
                                      "heading_ki", "omega_max", "k_att", "d_m", "eta", "rho0_m",
                                      "v_max_m_s", "theta_rad", "min_distance_m"}));
  EXPECT_EQ(s.parameters[1].hi, 2.0);
  EXPECT_FALSE(s.parameters[1].log);  // an entry gives the whole bounds
  EXPECT_EQ(s.weights.safe_clearance_m, 0.45);
  EXPECT_EQ(s.weights.failure, TuneCostWeights{}.failure);
}

TEST(TuneBounds, AStartOutsideTheTablesBoundsIsRefused) {
  try {
    DefaultTuneSpace(Start("smc", {{"q1", 7.0}}));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(
                              "controllers: smc: q1: the start value 7 is outside [lo, hi] = "
                              "[0.05, 5]"));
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
  EXPECT_NE(
      ErrorOf("version: 1\ncontrollers: {smc: {q1: {lo: 0.1, hi: 1, high: 2}}}\n").find("high"),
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
  EXPECT_GT(r.best.apf.v_max_m_s, 0.2);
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
  EXPECT_EQ(a.best.controller, b.best.controller);
  EXPECT_EQ(ApfSettings(a.best.apf), ApfSettings(b.best.apf));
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
  const GncConfig s = p.space.start;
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
  const GncConfig s = p.space.start;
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
  const std::string path =
      WriteTemp("settings.yaml", GncSettingsToYaml(s, "made by a test\nline 2"));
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
