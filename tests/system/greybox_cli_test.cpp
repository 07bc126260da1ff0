// `ugv identify --model greybox` end to end: record a small dataset on the
// twin, identify devastator-tracks on it, validate it, and fly a mission with
// the model as the plant. Launches processes: label `system` (this folder).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../cli/cli_util.h"

namespace ugv::testing_cli {
namespace {

TEST(GreyboxCli, IdentifiesADevastatorAndFliesAMissionOnIt) {
  const fs::path dir = Scratch("greybox_cli");
  const std::string data = (dir / "data").string(), model = (dir / "gb.json").string();
  ASSERT_EQ(RunUgv("record --out " + data + " --samples 300 --experiments 1,1,1,0 --seed 3").status,
            0);
  const Result fit = RunUgv("identify --data " + data +
                            "/dataset.yaml --structure devastator-tracks "
                            "--initial-state fixed --window 0 --max-iterations 4 --json --out " +
                            model);
  ASSERT_EQ(fit.status, 0) << fit.err;
  const nlohmann::json j = nlohmann::json::parse(fit.out);
  EXPECT_EQ(j["model"]["structure"], "greybox");
  EXPECT_EQ(j["model"]["greybox"], "devastator-tracks");
  // A physical model of the twin fits its unseen experiment well even after a few iterations.
  for (const auto& o : j["validation"]["outputs"])
    EXPECT_GT(o["fit_simulation_pct"].get<double>(), 80.0);
  const Result val =
      RunUgv("validate --model " + model + " --data " + data + "/dataset.yaml --json");
  ASSERT_EQ(val.status, 0) << val.err;
  EXPECT_EQ(nlohmann::json::parse(val.out)["model"]["structure"], "greybox");
  const Result sim = RunUgv("simulate --mission real --plant " + model + " --json");
  ASSERT_EQ(sim.status, 0) << sim.err;
  EXPECT_EQ(nlohmann::json::parse(sim.out)["termination"], "goal");
}

// The grey-box structure of the benchmark, the command of
// docs/identification.md: free-run RMSE on the test record within the
// 0.25 V target (0.231 V measured; the published grey box: 0.191 V). 5 s in
// a Release build, about 9 min under ASan: hence the label `system`.
TEST(GreyboxCli, CascadedTanksMeetsTheBenchmarkTarget) {
  const fs::path dir = Scratch("greybox_tanks");
  const Result r =
      RunUgv("identify " + TankArgs() +
             " --structure cascaded-tanks --initial-state fit --starts 20 --json --out " +
             (dir / "m.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_LE(j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.25);
  EXPECT_LE(j["estimation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.17);
  EXPECT_EQ(j["model"]["covariance"], "ok");
  for (const auto& p : j["model"]["estimates"])
    if (!p["fixed"].get<bool>()) {
      EXPECT_FALSE(p["at_bound"].get<bool>()) << p["name"];
    }
}

// The deterministic alternative of docs/identification.md: one start with a
// linear sensor, then one start of the whole structure from that model.
TEST(GreyboxCli, InitRefinesASavedModel) {
  const fs::path dir = Scratch("greybox_init_tanks");
  const std::string linear = (dir / "linear.json").string();
  const Result first = RunUgv("identify " + TankArgs() +
                              " --structure cascaded-tanks --initial-state fit "
                              "--fix sensor_quadratic,sensor_cubic --out " +
                              linear);
  ASSERT_EQ(first.status, 0) << first.err;
  const Result r = RunUgv("identify " + TankArgs() + " --init " + linear +
                          " --initial-state fit --json --out " + (dir / "m.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"]["greybox"], "cascaded-tanks");
  EXPECT_EQ(j["model"]["init"], linear);
  EXPECT_LE(j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.25);
  // It started where the saved model ended: below that model's estimation RMSE (0.274 V).
  const nlohmann::json saved = nlohmann::json::parse(Slurp(linear));
  EXPECT_LT(j["estimation"]["outputs"][0]["rmse_simulation"].get<double>(),
            saved["provenance"]["estimation"]["outputs"][0]["rmse_simulation"].get<double>());
}

// The hybrid of docs/identification.md ("Hybrid: grey box + neural
// residual"): the grey box of the test above plus a residual network of 4
// units, checked on the estimation data's tail and fitted jointly; free-run
// RMSE on the test record within 0.19 V (0.178 V measured, seeds 1 to 5; the
// grey box alone 0.231 V). About 10 s in a Release build.
TEST(GreyboxCli, CascadedTanksHybridMeetsTheTarget) {
  const fs::path dir = Scratch("greybox_tanks_hybrid");
  const std::string model = (dir / "m.json").string();
  const Result r = RunUgv("identify " + TankArgs() +
                          " --structure cascaded-tanks --initial-state fit --starts 20 "
                          "--residual-units 4 --json --out " +
                          model);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["model"]["greybox"], "cascaded-tanks+residual4");
  EXPECT_TRUE(j["model"]["residual_network"].get<bool>());
  EXPECT_LE(j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.19);
  EXPECT_LE(j["estimation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.11);
  // The file names the hybrid, and validate reloads it to the same score.
  EXPECT_EQ(nlohmann::json::parse(Slurp(model))["greybox"], "cascaded-tanks+residual4");
  const Result val = RunUgv("validate --model " + model + " " + TankArgs() + " --json");
  ASSERT_EQ(val.status, 0) << val.err;
  EXPECT_EQ(nlohmann::json::parse(val.out)["validation"]["outputs"][0]["rmse_simulation"],
            j["validation"]["outputs"][0]["rmse_simulation"]);
}

TEST(GreyboxCli, RefusesAModelWithAParameterOutsideItsBounds) {
  const fs::path dir = Scratch("greybox_bounds");
  const std::string model = (dir / "gb.json").string();
  const std::string csv = (dir / "d.csv").string();
  {
    std::ofstream out(csv);
    out << "u,y\n";
    for (int t = 0; t < 60; ++t) out << (t % 20 < 10 ? 3.0 : 5.0) << "," << 5.0 + 0.01 * t << "\n";
  }
  ASSERT_EQ(RunUgv("identify --data " + csv +
                   " --inputs u --outputs y --ts 4 --structure "
                   "cascaded-tanks --max-iterations 1 --window 0 --out " +
                   model)
                .status,
            0);
  nlohmann::json j = nlohmann::json::parse(Slurp(model));
  for (auto& p : j["parameters"])
    if (p["name"] == "k5") p["value"] = 12.5;  // bounds [0, 10]
  std::ofstream(model) << j.dump();
  const Result r =
      RunUgv("validate --model " + model + " --data " + csv + " --inputs u --outputs y --ts 4");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("parameter k5 = 12.5 - is outside its bounds [0, 10]"), std::string::npos)
      << r.err;
}

TEST(GreyboxCli, RefusesToStartFromAModelOfAnotherStructure) {
  const fs::path dir = Scratch("greybox_init");
  const std::string csv = (dir / "d.csv").string();
  {
    std::ofstream out(csv);
    out << "u,y\n";
    for (int t = 0; t < 60; ++t) out << (t % 20 < 10 ? 3.0 : 5.0) << "," << 5.0 + 0.01 * t << "\n";
  }
  const std::string devastator =
      std::string(UGV_SOURCE_DIR) + "/data/models/devastator_greybox.json";
  const Result r = RunUgv("identify --data " + csv +
                          " --inputs u --outputs y --ts 4 --structure "
                          "cascaded-tanks --init " +
                          devastator + " --out " + (dir / "m.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("--init " + devastator + ": a devastator-tracks model, not cascaded-tanks"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
}

}  // namespace
}  // namespace ugv::testing_cli
