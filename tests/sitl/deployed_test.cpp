// `ugv demo --deployed`, short: the thesis's workflow on the deployed stack —
// the identification protocol recorded through ugv-firmware (on the twin, 4 times
// faster than real time), the thesis preset identified from it, the thesis
// missions simulated on that model and the 'real' mission flown in SITL beside
// the simulation on it — and the round trip against the same protocol recorded
// directly on the twin.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../cli/cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(DeployedDemo, ShortProtocolRecordsThroughTheFirmwareIdentifiesAndFliesTheModel) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ugv_deployed_" + std::to_string(getpid()));
  fs::remove_all(dir);
  // 6 experiments of 250 samples (25 s each in the firmware's time, about 6 s at x4):
  // 1000 estimation samples, the fewest the thesis preset's 545 parameters allow with margin.
  const auto r = ugv::testing_cli::RunUgv(
      "demo --deployed --time-scale 4 --samples 250 --experiments 2,1,2,1 --out " + dir.string());
  // 0, or 3 when a simulated mission on this small model fails; the checks below say which.
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  EXPECT_THAT(r.out, HasSubstr("== 1/5 record 6 experiments of 250 samples through ugv-firmware"));
  EXPECT_THAT(r.out, HasSubstr("== summary"));
  EXPECT_THAT(r.out, HasSubstr("round trip omega_left_rad_s (validation free run)"));

  std::ifstream in(dir / "summary.json");
  nlohmann::json j;
  ASSERT_NO_THROW(in >> j) << "no summary.json in " << dir;
  // The firmware recording is complete and identifies a model with finite fits.
  const std::string manifest = ugv::testing_cli::Slurp(dir / "data_firmware" / "dataset.yaml");
  EXPECT_THAT(manifest, HasSubstr("generator: ugv record --firmware"));
  EXPECT_THAT(manifest, HasSubstr("complete: true"));
  for (const char* id : {"identify", "identify_twin"})
    for (const auto& o : j[id]["validation"]["outputs"]) {
      ASSERT_TRUE(o["fit_prediction_pct"].is_number()) << id << ": " << o.dump();
      EXPECT_GT(o["fit_prediction_pct"].get<double>(), 50.0) << id << ": " << o.dump();
    }
  ASSERT_TRUE(j["round_trip"]["max_abs_difference_pp"].is_number());
  // Every thesis mission was simulated on the model from the firmware recording...
  for (const char* run : {"obstacle-free/smc", "obstacle-free/pid", "obstacles/smc",
                          "obstacles/pid", "real/smc", "real/pid"})
    EXPECT_TRUE(j["simulate"].contains(run)) << run;
  EXPECT_TRUE(j["simulate"]["real/smc"]["success"].get<bool>()) << j["simulate"]["real/smc"].dump();
  // ... and the SITL mission flew beside the simulation on that model.
  EXPECT_TRUE(j["sitl"]["success"].get<bool>()) << j["sitl"].dump();
  EXPECT_THAT(j["sitl"]["simulation"]["plant"].get<std::string>(),
              HasSubstr("narx_from_firmware.json"));
}

// The round trip: the protocol of the bundled dataset (data/devastator: 4 + 1
// constant-PWM and 4 + 2 joystick experiments of 2400 samples) recorded through
// ugv-firmware at 16 x real time and directly on the twin, the thesis preset
// identified from each. The two datasets differ only by the encoders' quantisation
// (a count more or less in a row, about 1 % of the RMS speed), so what the
// identification makes of them must agree: the validation one-step fits within
// 3 percentage points per wheel, the free-run fits within 5. The free run gets
// the wider bound because the preset's free-run fit has a spread of its own: on
// this protocol 1 % of noise on the same data moves it over 3.6 points (92.0 -
// 95.6 % left, scripts/fit-spread.py; the one-step fit over 0.6), on shorter ones
// far more (docs/deployed.md, "the thesis preset's spread"). About 3.5 minutes.
TEST(DeployedDemo, TheBundledProtocolThroughTheFirmwareIdentifiesAsTheTwinRecordingDoes) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ugv_roundtrip_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const auto r = ugv::testing_cli::RunUgv(
      "demo --deployed --time-scale 16 --samples 2400 --experiments 4,1,4,2 --out " + dir.string());
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  EXPECT_THAT(r.out, HasSubstr("round trip omega_left_rad_s (validation one-step)"));
  std::ifstream in(dir / "summary.json");
  nlohmann::json j;
  ASSERT_NO_THROW(in >> j) << "no summary.json in " << dir;
  const std::string manifest = ugv::testing_cli::Slurp(dir / "data_firmware" / "dataset.yaml");
  EXPECT_THAT(manifest, HasSubstr("complete: true"));
  const auto& rt = j["round_trip"];
  for (const char* wheel : {"omega_left_rad_s", "omega_right_rad_s"}) {
    const auto& pred = rt[wheel]["prediction"];
    const auto& free = rt[wheel];
    ASSERT_TRUE(pred["difference_pp"].is_number() && free["difference_pp"].is_number())
        << rt.dump(2);
    std::printf("[ measured ] %s: one-step %.2f / %.2f %% direct, free run %.2f / %.2f %% direct\n",
                wheel, pred["through_firmware_pct"].get<double>(),
                pred["direct_twin_pct"].get<double>(), free["through_firmware_pct"].get<double>(),
                free["direct_twin_pct"].get<double>());
    EXPECT_LE(std::abs(pred["difference_pp"].get<double>()), 3.0) << wheel << " (" << dir << ")";
    EXPECT_LE(std::abs(free["difference_pp"].get<double>()), 5.0) << wheel << " (" << dir << ")";
    // Both are good models, not two equally poor ones.
    EXPECT_GT(free["direct_twin_pct"].get<double>(), 90.0) << rt.dump(2);
  }
  EXPECT_TRUE(j["sitl"]["success"].get<bool>()) << j["sitl"].dump();
  fs::remove_all(dir);
}

}  // namespace
