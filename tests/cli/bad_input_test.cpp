// Bad input and faults, as a new user meets them: every case gives one clear
// error line (or the right result) and the documented exit status
// (docs/cli.md). Inputs are generated here, not committed.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace ugv::testing_cli;

const std::string kSource = UGV_SOURCE_DIR;
const std::string kThesisModel = kSource + "/data/models/devastator_narx_thesis.json";
const std::string kJoystick = kSource + "/data/devastator/joystick_05.csv";

// A one-input one-output CSV: a first-order system driven by a square wave,
// with `cell` written in row `row` of column y when given.
fs::path WriteSystemCsv(const fs::path& dir, const std::string& cell = "", int row = 100) {
  const fs::path p = dir / "data.csv";
  std::ofstream out(p);
  out << "u,y\n";
  double y = 0.0;
  for (int t = 0; t < 400; ++t) {
    const double u = (t / 25) % 2 ? 1.0 : -1.0;
    y = 0.8 * y + 0.3 * u;
    out << u << ',';
    if (t == row && !cell.empty())
      out << cell << '\n';
    else
      out << y << '\n';
  }
  return p;
}

// Row 1 and 7: an overflowing cell is refused naming the channel (no crash, no model).
TEST(BadInput, HugeCellIsRefusedNamingTheChannel) {
  const fs::path dir = Scratch("huge");
  for (const std::string cell : {"1e308", "1e200", "1e20"}) {
    const fs::path csv = WriteSystemCsv(dir, cell);
    for (const std::string model : {"", "--nonlinearity linear", "--model arx"}) {
      const Result r =
          RunUgv("identify --data " + csv.string() + " --inputs u --outputs y --ts 0.1 " + model +
                 " --out " + (dir / "m.json").string());
      ExpectOneLineError(r, 1, "output 'y'");
      EXPECT_THAT(r.err, HasSubstr("sample 101")) << cell << " " << model;
      EXPECT_THAT(r.out, Not(HasSubstr("model written")));
      EXPECT_FALSE(fs::exists(dir / "m.json"));
    }
  }
}

// Row 7: non-finite numbers never make it into or out of a model file.
TEST(BadInput, NonFiniteModelsAreErrors) {
  const fs::path dir = Scratch("nonfinite");
  nlohmann::json j;
  std::ifstream(kThesisModel) >> j;
  // 1e999 in the file: refused on load, naming the field.
  {
    std::string text = j.dump();
    const std::string key = "\"offset\":";
    const auto at = text.find(key);
    ASSERT_NE(at, std::string::npos);
    const auto end = text.find_first_of(",}", at + key.size());
    text.replace(at + key.size(), end - at - key.size(), "1e999");
    std::ofstream(dir / "inf.json") << text;
    const Result r = RunUgv("validate --model " + (dir / "inf.json").string() + " --data " +
                            kJoystick + " --ts 0.1");
    ExpectOneLineError(r, 1, "inf.json");
    EXPECT_THAT(r.err, HasSubstr("1e999"));
    EXPECT_THAT(r.err, HasSubstr("not a finite number"));
  }
  // Weights of 1e308: the outputs overflow; validate and simulate say so and fail. (Without
  // the output saturation, which would clamp the finite 1e308 into the estimation range.)
  ASSERT_TRUE(j.contains("output_limits"));
  j.erase("output_limits");
  for (auto& map : j["nonlinearities"]) map["offset"] = 1e308;
  std::ofstream(dir / "huge.json") << j.dump();
  {
    const Result r = RunUgv("validate --model " + (dir / "huge.json").string() + " --data " +
                            kJoystick + " --ts 0.1");
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("not finite"));
    EXPECT_THAT(r.out, Not(HasSubstr("nan")));
  }
  {
    const Result r = RunUgv("simulate --mission real --plant " + (dir / "huge.json").string());
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("non-finite wheel speed"));
  }
}

// Row 2: a .mat header claiming 10^9 rows is refused before allocating; a truncated file says so.
TEST(BadInput, MatFileLyingAboutItsSizeIsRefusedAtOnce) {
  const fs::path dir = Scratch("mat");
  const fs::path good = dir / "good.mat";
  {
    mat_t* mat = Mat_CreateVer(good.c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(mat, nullptr);
    std::vector<double> u(200), y(200);
    for (int i = 0; i < 200; ++i) {
      u[static_cast<std::size_t>(i)] = (i / 20) % 2;
      y[static_cast<std::size_t>(i)] = 0.5 * u[static_cast<std::size_t>(i)];
    }
    for (auto [name, data] : {std::pair{"u", &u}, std::pair{"y", &y}}) {
      std::size_t dims[2] = {200, 1};
      matvar_t* v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data->data(), 0);
      ASSERT_EQ(Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE), 0);
      Mat_VarFree(v);
    }
    Mat_Close(mat);
  }
  std::string bytes = Slurp(good);
  // The dimensions sub-element of each variable: int32 200, int32 1. Claim 10^9 rows.
  const std::string dims("\xC8\x00\x00\x00\x01\x00\x00\x00", 8);
  const std::string lie("\x00\xCA\x9A\x3B\x01\x00\x00\x00", 8);
  std::string lying = bytes;
  for (auto at = lying.find(dims); at != std::string::npos; at = lying.find(dims, at + 8))
    lying.replace(at, 8, lie);
  ASSERT_NE(lying, bytes);
  std::ofstream(dir / "liedims.mat", std::ios::binary) << lying;
  const Result r =
      RunUgv("identify --data " + (dir / "liedims.mat").string() +
             " --inputs u --outputs y --ts 0.1 --model arx --out " + (dir / "m.json").string());
  ExpectOneLineError(r, 1, "liedims.mat");
  EXPECT_THAT(r.err, HasSubstr("1000000000 elements"));

  // Inside a matrix: a small data element (at most 4 bytes) claiming 32, and a sub-element
  // running past its matrix; matio sized buffers from such counts (1 GB for a 336-byte file).
  ASSERT_EQ(bytes.substr(136, 4), std::string("\x06\x00\x00\x00", 4));  // u's array flags: miUINT32
  std::string small = bytes;
  small.replace(136, 4, std::string("\x06\x00\x20\x00", 4));
  std::ofstream(dir / "small.mat", std::ios::binary) << small;
  const Result sm =
      RunUgv("identify --data " + (dir / "small.mat").string() +
             " --inputs u --outputs y --ts 0.1 --model arx --out " + (dir / "m.json").string());
  ExpectOneLineError(sm, 1, "small.mat");
  EXPECT_THAT(sm.err, HasSubstr("small data element at byte 136 claims 32 bytes"));
  std::string overrun = bytes;
  overrun.replace(156, 4, std::string("\xF0\xFF\xFF\x7F", 4));  // the dimensions' byte count
  std::ofstream(dir / "overrun.mat", std::ios::binary) << overrun;
  const Result ov =
      RunUgv("identify --data " + (dir / "overrun.mat").string() +
             " --inputs u --outputs y --ts 0.1 --model arx --out " + (dir / "m.json").string());
  ExpectOneLineError(ov, 1, "overrun.mat");
  EXPECT_THAT(ov.err, HasSubstr("the sub-element at byte 152 declares 2147483632 bytes"));

  // Two files fuzz_mat found (fuzz/corpus/mat/regress_*): a cell claiming 8e8 elements in 152
  // bytes, and a MAT 5 file carrying an HDF5 signature at byte 512 (matio reads it as MAT 5).
  for (const auto& [file, message] :
       {std::pair{"regress_cell_dims_oom.mat",
                  "the cell or struct at byte 1272 claims 805306369 elements"},
        std::pair{"regress_hdf5_signature_in_mat5.mat",
                  "the sub-element at byte 240 declares 1090519048 bytes"}}) {
    const Result f =
        RunUgv("identify --data " + kSource + "/fuzz/corpus/mat/" + file +
               " --inputs x --outputs x --ts 0.1 --model arx --out " + (dir / "m.json").string());
    ExpectOneLineError(f, 1, file);
    EXPECT_THAT(f.err, HasSubstr(message));
  }

  std::ofstream(dir / "cut.mat", std::ios::binary) << bytes.substr(0, bytes.size() - 100);
  const Result t =
      RunUgv("identify --data " + (dir / "cut.mat").string() +
             " --inputs u --outputs y --ts 0.1 --model arx --out " + (dir / "m.json").string());
  ExpectOneLineError(t, 1, "cut.mat");
  EXPECT_THAT(t.err, HasSubstr("truncated"));
}

// Row 4: SIGINT stops a long Monte-Carlo campaign and keeps the runs done.
TEST(BadInput, InterruptedMonteCarloPrintsThePartialStatistics) {
  const fs::path dir = Scratch("mc_sigint");
  UgvProcess p({"montecarlo", "--mission", "obstacle-free", "--runs", "10000000", "--threads", "2"},
               dir);
  ASSERT_TRUE(WaitFor([&] { return p.err().find("/10000000 runs") != std::string::npos; }, 120.0))
      << p.err();
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(60.0), 130) << p.err();
  EXPECT_THAT(p.out(), HasSubstr("PARTIAL"));
  EXPECT_THAT(p.out(), HasSubstr("success rate"));
  EXPECT_THAT(p.err(), HasSubstr("interrupted"));
}

// Row 14: an interrupted identification writes the best model so far and exits 130.
TEST(BadInput, InterruptedIdentifyKeepsTheModelAndExits130) {
  const fs::path dir = Scratch("id_sigint");
  const fs::path model = dir / "m.json";
  UgvProcess p({"identify", "--data", kSource + "/data/devastator/dataset.yaml", "--nonlinearity",
                "sigmoidnet", "--units", "40", "--na", "2", "--nb", "2", "--nk", "1", "--focus",
                "simulation", "--max-iterations", "500", "--out", model.string()},
               dir);
  ASSERT_TRUE(WaitFor([&] { return Catches(p.pid(), SIGINT); }, 60.0));
  ASSERT_EQ(kill(p.pid(), SIGINT), 0);
  EXPECT_EQ(p.Wait(300.0), 130) << p.err();
  EXPECT_TRUE(fs::exists(model));
  EXPECT_THAT(p.err(), HasSubstr("interrupted"));
  EXPECT_THAT(p.out(), Not(HasSubstr("cost 0 -> 0")));
}

fs::path WriteMission(const fs::path& dir, const std::string& file, const std::string& body) {
  const fs::path p = dir / file;
  std::ofstream(p) << "version: 1\nstart: {x_m: 0, y_m: 0}\n" << body;
  return p;
}

// Row 5: mission names cannot escape --out; a second mission of the same name does not overwrite.
TEST(BadInput, MissionNamesStayInsideTheOutputDirectory) {
  const fs::path dir = Scratch("escape");
  const fs::path out = dir / "deep" / "ow2";
  const fs::path m = WriteMission(dir, "m.yaml", "name: ../../escaped\ngoal: {x_m: 1, y_m: 0}\n");
  const Result r = RunUgv("simulate --mission " + m.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (e.path() == m) continue;
    EXPECT_EQ(rel.rfind("..", 0), std::string::npos) << e.path() << " is outside " << out;
  }
  // The same name, another mission: refused, the first mission's files intact.
  const std::string before = Slurp(out / "escaped_smc.csv");
  ASSERT_FALSE(before.empty());
  const fs::path other =
      WriteMission(dir, "other.yaml", "name: ../../escaped\ngoal: {x_m: 0, y_m: 1}\n");
  const Result second = RunUgv("simulate --mission " + other.string() + " --out " + out.string());
  ExpectOneLineError(second, 1, "different mission named '../../escaped'");
  EXPECT_EQ(Slurp(out / "escaped_smc.csv"), before);
  // Rerunning the first one replaces its own files.
  EXPECT_EQ(RunUgv("simulate --mission " + m.string() + " --out " + out.string()).status, 0);
}

// Row 6: channel names and units are checked against the model file.
TEST(BadInput, ValidateRefusesSwappedChannels) {
  const std::string base =
      "validate --model " + kThesisModel + " --data " + kJoystick + " --ts 0.1 ";
  const Result swapped = RunUgv(
      base + "--inputs pwm_right_us,pwm_left_us --outputs omega_left_rad_s,omega_right_rad_s");
  ExpectOneLineError(swapped, 1, "input 1 of the data is 'pwm_right_us'");
  EXPECT_THAT(swapped.err, HasSubstr("--allow-channel-rename"));
  const Result renamed =
      RunUgv(base +
             "--inputs pwm_right_us,pwm_left_us --outputs omega_left_rad_s,omega_right_rad_s "
             "--allow-channel-rename --json");
  EXPECT_EQ(renamed.status, 0) << renamed.err;
  // Without --inputs/--outputs the model's own channel names are read.
  const Result defaults = RunUgv(base + "--json");
  ASSERT_EQ(defaults.status, 0) << defaults.err;
  const auto j = nlohmann::json::parse(defaults.out);
  EXPECT_GT(j["estimation"]["outputs"][0]["fit_simulation_pct"].get<double>(), 90.0);
}

// Row 8: duplicate keys and duplicate experiment names are errors with file and line.
TEST(BadInput, DuplicateYamlKeysAreErrorsWithTheLine) {
  const fs::path dir = Scratch("dupkeys");
  const fs::path m =
      WriteMission(dir, "dup.yaml", "goal: {x_m: 1, y_m: 0}\ngoal: {x_m: 5, y_m: 5}\n");
  ExpectOneLineError(RunUgv("simulate --mission " + m.string()), 1,
                     "dup.yaml:4: duplicate key 'goal' (first given at line 3)");
  const fs::path t =
      WriteMission(dir, "dupt.yaml", "goal: {x_m: 1, y_m: 0}\ntimeout_s: 30\ntimeout_s: 3\n");
  ExpectOneLineError(RunUgv("simulate --mission " + t.string()), 1, "duplicate key 'timeout_s'");

  std::string manifest = Slurp(kSource + "/data/devastator/dataset.yaml");
  fs::copy(kSource + "/data/devastator", dir / "data", fs::copy_options::recursive);
  std::ofstream(dir / "data/dataset.yaml") << "version: 1\n" << manifest;
  ExpectOneLineError(RunUgv("identify --model arx --data " + (dir / "data/dataset.yaml").string() +
                            " --out " + (dir / "m.json").string()),
                     1, "duplicate key 'version'");
  {
    const auto s = manifest.find("seed: ");
    ASSERT_NE(s, std::string::npos);
    std::ofstream(dir / "data/dataset.yaml")
        << manifest.substr(0, s) << "seed: 2n" << manifest.substr(s + 7);
    ExpectOneLineError(
        RunUgv("identify --model arx --data " + (dir / "data/dataset.yaml").string() + " --out " +
               (dir / "m.json").string()),
        1, "dataset.yaml (line 6): 'seed': expected a whole number");
  }
  const auto at = manifest.find("name: const_02");
  ASSERT_NE(at, std::string::npos);
  manifest.replace(at, 14, "name: const_01");
  std::ofstream(dir / "data/dataset.yaml") << manifest;
  ExpectOneLineError(RunUgv("identify --model arx --data " + (dir / "data/dataset.yaml").string() +
                            " --out " + (dir / "m.json").string()),
                     1, "duplicate experiment name 'const_01'");
}

// Row 9: PWM outside the period or not finite is refused, naming the flag.
TEST(BadInput, TwinPwmOutOfRangeIsRefused) {
  for (const std::string pwm : {"99999,0", "nan,0", "inf,inf", "-20001,0"}) {
    const Result r = RunUgv("twin --pwm " + pwm);
    ExpectOneLineError(r, 1, "ugv twin: error: --pwm");
  }
  EXPECT_EQ(RunUgv("twin --pwm 20000,-20000 --duration 0.5").status, 0);
}

// Row 11: resource bounds of mission files.
TEST(BadInput, MissionResourceBounds) {
  const fs::path dir = Scratch("resources");
  const fs::path t = WriteMission(dir, "long.yaml", "goal: {x_m: 1, y_m: 0}\ntimeout_s: 1e8\n");
  ExpectOneLineError(RunUgv("simulate --mission " + t.string()), 1, "timeout_s = 100000000");
  {
    std::ofstream out(dir / "many.yaml");
    out << "version: 1\nstart: {x_m: 0, y_m: 0}\ngoal: {x_m: 1, y_m: 0}\nobstacles:\n";
    for (int i = 0; i < 10001; ++i) out << "  - {x_m: " << 10 + i << ", y_m: 50}\n";
  }
  ExpectOneLineError(RunUgv("simulate --mission " + (dir / "many.yaml").string()), 1,
                     "10001 obstacles");
  {
    std::ofstream out(dir / "big.yaml");
    out << "version: 1\n";
    const std::string pad = "# " + std::string(1000, 'x') + "\n";
    for (int i = 0; i < 17 * 1024; ++i) out << pad;
  }
  ExpectOneLineError(RunUgv("simulate --mission " + (dir / "big.yaml").string()), 1,
                     "MiB a YAML file may have");
}

// Row 12: unclear messages made clear.
TEST(BadInput, ClearMessagesForCommonMistakes) {
  const fs::path dir = Scratch("unclear");
  const fs::path csv = WriteSystemCsv(dir);
  const std::string id = "identify --data " + csv.string() + " --inputs u --outputs y --ts 0.1 ";
  ExpectOneLineError(RunUgv(id + "--model arx --na -1 --out " + (dir / "m.json").string()), 1,
                     "--na");
  ExpectOneLineError(RunUgv(id + "--model arx --na 5000 --out " + (dir / "m.json").string()), 1,
                     "--na: order 5000 must be in 0 .. 1000");
  const Result big = RunUgv(id + "--model arx --na 300 --out " + (dir / "m.json").string());
  ExpectOneLineError(big, 1, "--na");
  EXPECT_THAT(big.err, HasSubstr("longest estimation experiment has 400"));
  ExpectOneLineError(
      RunUgv("validate --model " + dir.string() + " --data " + csv.string() + " --ts 0.1"), 1,
      "is a directory");
  ExpectOneLineError(RunUgv(id + "--model arx --out " + dir.string()), 1, "is a directory");
  ExpectOneLineError(RunUgv(id + "--model arx --out ''"), 1, "empty");
  for (const auto& e : fs::directory_iterator(fs::current_path()))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  EXPECT_FALSE(fs::exists(".tmp"));

  const Result bogus = RunUgv("bogus");
  ExpectOneLineError(bogus, 2, "unknown command 'bogus'");
  EXPECT_THAT(bogus.err, HasSubstr("identify"));
  const Result help = RunUgv("help");
  EXPECT_EQ(help.status, 0);
  EXPECT_THAT(help.out, HasSubstr("identify"));
  const Result help_sim = RunUgv("help simulate");
  EXPECT_EQ(help_sim.status, 0);
  EXPECT_THAT(help_sim.out, HasSubstr("--mission"));
  ExpectOneLineError(RunUgv(""), 2, "give a command");
}

// Row 13: command-line errors name the command and the option; exit 2.
TEST(BadInput, CommandLineErrorsNameCommandAndOption) {
  const Result runs = RunUgv("montecarlo --mission real --runs abc");
  ExpectOneLineError(runs, 2, "ugv montecarlo: error:");
  EXPECT_THAT(runs.err, HasSubstr("--runs"));
  const Result range = RunUgv("montecarlo --mission real --runs 0");
  ExpectOneLineError(range, 2, "ugv montecarlo: error:");
  EXPECT_THAT(range.err, HasSubstr("--runs"));
  const Result nan = RunUgv("twin --duration nan");
  ExpectOneLineError(nan, 2, "ugv twin: error:");
  EXPECT_THAT(nan.err, HasSubstr("--duration"));
  const Result lowpass = RunUgv("identify --data x.csv --lowpass inf --out m.json");
  ExpectOneLineError(lowpass, 2, "--lowpass");
  // An unsigned option does not wrap "-1" into 2^64 - 1.
  ExpectOneLineError(RunUgv("simulate --mission real --seed -1"), 2,
                     "--seed: '-1' must not be negative");
  // record checks where the dataset goes before running the protocol.
  ExpectOneLineError(RunUgv("record --out ''"), 1, "--out: the directory name is empty");
  ExpectOneLineError(RunUgv("record --samples 2000000 --out x"), 2, "--samples");
}

// Row 14: simulate/compare --strict exit 3 on a failed mission; 0 without.
TEST(BadInput, StrictMissionExitStatus) {
  const fs::path dir = Scratch("strict");
  // Feasible on paper (1 m at 0.45 m/s is 2.2 s) but too short for the robot.
  const fs::path m = WriteMission(dir, "short.yaml", "goal: {x_m: 1, y_m: 0}\ntimeout_s: 2.5\n");
  EXPECT_EQ(RunUgv("simulate --mission " + m.string()).status, 0);
  const Result strict = RunUgv("simulate --strict --mission " + m.string());
  ExpectOneLineError(strict, 3, "mission failed");
  EXPECT_THAT(strict.err, HasSubstr("timeout"));
  EXPECT_EQ(RunUgv("compare --strict --mission " + m.string()).status, 3);
  EXPECT_EQ(RunUgv("simulate --strict --mission real").status, 0);
  // A Monte-Carlo campaign with no success reports no time to goal, not 0 s.
  const Result mc = RunUgv("montecarlo --runs 4 --mission " + m.string());
  ASSERT_EQ(mc.status, 0) << mc.err;
  EXPECT_THAT(mc.out, HasSubstr("time to goal          - (no run)"));
  const Result mcj = RunUgv("montecarlo --runs 4 --json --mission " + m.string());
  ASSERT_EQ(mcj.status, 0) << mcj.err;
  EXPECT_TRUE(nlohmann::json::parse(mcj.out)["time_to_goal_s"]["mean"].is_null());
}

// Row 16: missions that cannot succeed are refused before they run, with the reason.
TEST(BadInput, ImpossibleMissionsAreRefused) {
  const fs::path dir = Scratch("impossible");
  const fs::path goal_in =
      WriteMission(dir, "goal_in.yaml",
                   "goal: {x_m: 2, y_m: 0}\nobstacles:\n  - {x_m: 2, y_m: 0, radius_m: 0.3}\n");
  ExpectOneLineError(RunUgv("simulate --mission " + goal_in.string()), 1,
                     "the goal (2, 0) is inside obstacles[0]");
  const fs::path start_in = WriteMission(
      dir, "start_in.yaml", "goal: {x_m: 2, y_m: 0}\nobstacles:\n  - {x_m: 0.1, y_m: 0}\n");
  ExpectOneLineError(RunUgv("simulate --mission " + start_in.string()), 1,
                     "is in collision with obstacles[0]");
  const fs::path far = WriteMission(dir, "far.yaml", "goal: {x_m: 20, y_m: 0}\ntimeout_s: 30\n");
  const Result r = RunUgv("simulate --mission " + far.string());
  ExpectOneLineError(r, 1, "needs at least");
  EXPECT_THAT(r.err, HasSubstr("timeout_s = 30"));
  // The goal close to an obstacle: allowed, with a warning.
  const fs::path near = WriteMission(
      dir, "near.yaml", "goal: {x_m: 2, y_m: 0}\nobstacles:\n  - {x_m: 2.5, y_m: 0}\n");
  const Result w = RunUgv("simulate --mission " + near.string());
  EXPECT_THAT(
      w.err,
      HasSubstr("ugv simulate: warning: mission near: the goal is 0.500 m from the surface"));
}

}  // namespace
