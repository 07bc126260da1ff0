// The default `ugv identify` (the automatic choice) on the bundled benchmarks,
// end to end. It trains neural state-space candidates on held-out blocks: a
// few seconds in a Release build, minutes under the sanitizers, hence the
// label `system` (this folder).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../cli/cli_util.h"

namespace ugv::testing_cli {
namespace {

nlohmann::json IdentifyJson(const std::string& args, const std::string& name) {
  const fs::path dir = Scratch(name);
  const Result r = RunUgv("identify " + args + " --out " + (dir / "m.json").string() + " --json");
  EXPECT_EQ(r.status, 0) << args << r.err;
  return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
}

// The default command, every choice made on estimation data only, against
// the published baselines: Cascaded Tanks free-run RMSE 0.413 V (polynomial
// NARX), DC motor RRSE 0.052 (SysIdentPy with lags chosen on a hold-out).
TEST(DefaultIdentify, BeatsThePublishedPolynomialNarxOnCascadedTanks) {
  const nlohmann::json j = IdentifyJson(TankArgs(), "ugv_cli_auto_tanks");
  ASSERT_TRUE(j.is_object());
  EXPECT_LE(j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 0.40);
  EXPECT_TRUE(j["validation"]["outputs"][0]["stable_free_run"].get<bool>());
  // arx, polynomial, sigmoidnet, wavenet, ss, each scored on 3 contiguous folds
  const auto& choice = j["model"]["auto"];
  EXPECT_EQ(choice["blocks"], "contiguous folds");
  ASSERT_EQ(choice["candidates"].size(), 5u);
  int chosen = 0;
  for (const auto& row : choice["candidates"]) {
    chosen += row["chosen"].get<bool>() ? 1 : 0;
    EXPECT_EQ(row["block_fit_pct"].size(), 3u) << row.dump();
  }
  EXPECT_EQ(chosen, 1);
  EXPECT_TRUE(j["residuals"].is_object());
}

TEST(DefaultIdentify, MeetsTheDcMotorTarget) {
  const nlohmann::json j =
      IdentifyJson(BenchmarkArgs("dc_motor_generator/generator_d500.csv", 1.0), "ugv_cli_auto_dc");
  ASSERT_TRUE(j.is_object());
  // SysIdentPy: 0.052; the target of the latent-state work: 0.030 (0.0284 measured, seed 1).
  EXPECT_LE(j["validation"]["outputs"][0]["nrmse_simulation"].get<double>(), 0.030);
}

}  // namespace
}  // namespace ugv::testing_cli
