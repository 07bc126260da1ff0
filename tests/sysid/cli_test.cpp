// The identify / validate commands end to end on the bundled benchmark file.

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "ugv/core/error.h"
#include "ugv/sysid/data/data_source.h"

namespace ugv {
namespace {

const std::string kTanks =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/cascaded_tanks/dataBenchmark.csv";
const std::string kGenerator =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/dc_motor_generator/generator_d500.csv";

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

// Like RunUgv, with stderr in `out` (for the error message).
Result RunUgvWithStderr(const std::string& args) {
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv " + args + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

// ctest runs the tests of this binary as parallel processes: one scratch folder each.
std::filesystem::path ScratchDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

bool IsPng(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::array<char, 8> sig{};
  in.read(sig.data(), sig.size());
  return in && std::string(sig.data(), sig.size()) == "\x89PNG\r\n\x1a\n";
}

std::string GeneratorArgs() {
  return "--data " + kGenerator + " --inputs uEst --outputs yEst --ts 1 --val-data " + kGenerator +
         " --val-inputs uVal --val-outputs yVal";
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
    for (const char* key :
         {"name", "fit_prediction_pct", "fit_simulation_pct", "rmse_prediction", "rmse_simulation",
          "nrmse_simulation", "fit_simulation_held_pct", "rmse_simulation_held",
          "nrmse_simulation_held", "stable_free_run_held"})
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
  // nk = 1: the held inputs are the recorded ones, the two free runs agree.
  EXPECT_EQ(j["validation"]["outputs"][0]["rmse_simulation_held"],
            j["validation"]["outputs"][0]["rmse_simulation"]);
  std::filesystem::remove(out);
}

TEST(Cli, ValidatePlotsWritesPngsAndTheResidualReport) {
  const auto dir = ScratchDir("ugv_cli_plots");
  const std::string model = (dir / "arx.json").string();
  ASSERT_EQ(
      RunUgv("identify " + GeneratorArgs() + " --model arx --na 1 --nb 1 --nk 1 --out " + model)
          .status,
      0);
  const auto plots = dir / "plots" / "nested";  // created with its parents
  const Result v = RunUgv("validate --model " + model + " " + GeneratorArgs() + " --plots " +
                          plots.string() + " --json");
  ASSERT_EQ(v.status, 0);
  const auto j = nlohmann::json::parse(v.out);
  const auto& res = j["residuals"];
  EXPECT_EQ(res["data"], "validation");
  EXPECT_EQ(res["max_tau"], 25);
  EXPECT_EQ(res["samples"], 500 - 1);  // max_lag = 1 initial sample left out
  EXPECT_NEAR(res["bound_99"].get<double>(), 2.576 / std::sqrt(499.0), 1e-12);
  const auto& o = res["outputs"][0];
  EXPECT_EQ(o["name"], "yEst");  // validation columns take the model's channel names
  ASSERT_EQ(o["autocorrelation"].size(), 26u);
  EXPECT_NEAR(o["autocorrelation"][0].get<double>(), 1.0, 1e-12);
  EXPECT_TRUE(o["white"].is_boolean());
  EXPECT_TRUE(o["independent_of_inputs"].is_boolean());
  ASSERT_EQ(o["cross_correlation"].size(), 1u);
  EXPECT_EQ(o["cross_correlation"][0]["input"], "uEst");
  EXPECT_EQ(o["cross_correlation"][0]["values"].size(), 51u);

  for (const char* stem :
       {"compare_yEst_validation", "resid_autocorr_yEst", "resid_crosscorr_yEst"})
    EXPECT_TRUE(std::filesystem::exists(plots / (std::string(stem) + ".csv"))) << stem;
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "gnuplot is not installed (scripts/install-deps.sh): CSV checked, no PNG";
  for (const char* stem :
       {"compare_yEst_validation", "resid_autocorr_yEst", "resid_crosscorr_yEst"}) {
    const auto png = plots / (std::string(stem) + ".png");
    EXPECT_TRUE(IsPng(png)) << png;
    bool listed = false;
    for (const auto& f : j["plots"]) listed = listed || f.get<std::string>() == png.string();
    EXPECT_TRUE(listed) << png << " not in \"plots\"";
  }
  std::filesystem::remove_all(dir);
}

TEST(Cli, ValidatePlotsDirThatCannotBeCreatedIsNamed) {
  const auto dir = ScratchDir("ugv_cli_plots_bad");
  const std::string model = (dir / "arx.json").string();
  ASSERT_EQ(
      RunUgv("identify " + GeneratorArgs() + " --model arx --na 1 --nb 1 --nk 1 --out " + model)
          .status,
      0);
  // A regular file where the directory should go.
  const std::string blocked = (dir / "arx.json" / "plots").string();
  const Result v =
      RunUgvWithStderr("validate --model " + model + " " + GeneratorArgs() + " --plots " + blocked);
  EXPECT_EQ(v.status, 1);
  EXPECT_NE(v.out.find("--plots " + blocked), std::string::npos) << v.out;
  std::filesystem::remove_all(dir);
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

namespace ugv {
namespace {

nlohmann::json IdentifyJson(const std::string& args, const std::string& name) {
  const auto dir = ScratchDir(name);
  const Result r = RunUgv("identify " + args + " --out " + (dir / "m.json").string() + " --json");
  EXPECT_EQ(r.status, 0) << args;
  return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
}

TEST(Cli, PolynomialTermsAreReportedReadably) {
  const nlohmann::json j =
      IdentifyJson(GeneratorArgs() + " --nonlinearity polynomial --na 5 --nb 5 --nk 1 --degree 2",
                   "ugv_cli_poly");
  ASSERT_TRUE(j.is_object());
  const auto& terms = j["model"]["terms"][0];
  ASSERT_GE(terms.size(), 2u);
  EXPECT_EQ(terms[0]["term"], "yEst(t-1)");
  EXPECT_EQ(j["model"]["nonlinearity"], "polynomial");
}

TEST(Cli, FlagsOfAnotherModelAreRefused) {
  const auto dir = ScratchDir("ugv_cli_flags");
  const Result r = RunUgvWithStderr("identify " + TankArgs() + " --model arx --degree 2 --out " +
                                    (dir / "m.json").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("--degree applies to --model narx"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.json"));
}

}  // namespace
}  // namespace ugv
