// The identify / validate commands end to end on the bundled benchmark file.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "ugv/core/error.h"
#include "ugv/sysid/data_source.h"

namespace ugv {
namespace {

const std::string kTanks =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/cascaded_tanks/dataBenchmark.csv";

struct Result {
  int status;
  std::string out;
};

Result RunUgv(const std::string& args) {
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv " + args + " 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

std::string TankArgs() {
  return "--data " + kTanks + " --inputs uEst --outputs yEst --ts 4 --val-data " + kTanks +
         " --val-inputs uVal --val-outputs yVal";
}

TEST(Cli, IdentifyJsonHasTheDocumentedShape) {
  const std::string out = (std::filesystem::temp_directory_path() / "ugv_cli_arx.json").string();
  const Result r = RunUgv("identify " + TankArgs() + " --model arx --na 2 --nb 2 --nk 1 --out " +
                          out + " --json");
  ASSERT_EQ(r.status, 0);
  const auto j = nlohmann::json::parse(r.out);
  for (const char* part : {"estimation", "validation"}) {
    ASSERT_TRUE(j[part]["outputs"].is_array());
    const auto& o = j[part]["outputs"][0];
    for (const char* key : {"name", "fit_prediction_pct", "fit_simulation_pct", "rmse_prediction",
                            "rmse_simulation", "nrmse_simulation"})
      EXPECT_TRUE(o.contains(key)) << part << "." << key;
    EXPECT_TRUE(j[part].contains("fpe"));
  }
  EXPECT_TRUE(j["model"].is_object());
  EXPECT_TRUE(j["fit_time_s"].is_number());
  // The published LTI ARX reaches 0.685 V on this split; ours must be in that range.
  EXPECT_LT(j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 1.5);

  const Result v = RunUgv("validate --model " + out + " " + TankArgs() + " --json");
  ASSERT_EQ(v.status, 0);
  EXPECT_NEAR(
      nlohmann::json::parse(v.out)["validation"]["outputs"][0]["rmse_simulation"].get<double>(),
      j["validation"]["outputs"][0]["rmse_simulation"].get<double>(), 1e-12);
  std::filesystem::remove(out);
}

TEST(Cli, UnknownColumnFailsWithExitStatusOne) {
  EXPECT_EQ(RunUgv("identify --data " + kTanks +
                   " --inputs nope --outputs yEst --ts 4 --model arx --na 1 --nb 1 "
                   "--nk 1 --out /dev/null")
                .status,
            1);
}

TEST(DataSource, UnknownColumnNamesTheColumn) {
  DataSource s;
  s.path = kTanks;
  s.inputs = {"uEst"};
  s.outputs = {"nope"};
  s.sample_time_s = 4.0;
  try {
    LoadDataSource(s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
}

TEST(DataSource, CsvNeedsASampleTime) {
  DataSource s;
  s.path = kTanks;
  s.inputs = {"uEst"};
  s.outputs = {"yEst"};
  EXPECT_THROW(LoadDataSource(s), InputError);
}

TEST(DataSource, ManifestRejectsColumnFlags) {
  DataSource s;
  s.path = std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml";
  s.inputs = {"pwm_left_us"};
  EXPECT_THROW(LoadDataSource(s), InputError);
}

}  // namespace
}  // namespace ugv
