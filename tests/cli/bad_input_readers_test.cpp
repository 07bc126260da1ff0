// Bad input and faults, second round: the readers. One input-file policy for
// every reader (regular files only, after following symbolic links; limits that
// hold for devices; bounded key reads), depth bounds in the decoders, and short
// quotes of long values. Every case gives one error line naming the file or
// setting, the documented exit status (docs/cli.md), returns instead of hanging,
// and writes nothing. Inputs are generated here, not committed.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace ugv::testing_cli;

const std::string kSource = UGV_SOURCE_DIR;

// `ugv ARGS` as a child process: a reader that blocks (a FIFO opened for reading
// waits for a writer) is killed after 20 s and fails the test instead of hanging it.
Result RunUgvBounded(const std::vector<std::string>& args, const fs::path& dir) {
  UgvProcess p(args, dir);
  const int status = p.Wait(20.0);
  return {status, p.out(), p.err()};
}

// Another program of the build (ugv-firmware, ugv-companion) with a time limit.
Result RunProgram(const std::string& program, const std::string& args, const fs::path& dir) {
  const std::string out = (dir / "prog.out").string(), err = (dir / "prog.err").string();
  const std::string cmd = "timeout -s KILL 20 " + std::string(UGV_BIN_DIR) + "/" + program + " " +
                          args + " >" + out + " 2>" + err + " </dev/null";
  return {DecodeStatus(std::system(cmd.c_str())), Slurp(out), Slurp(err)};
}

// A one-input one-output CSV of a first-order system.
fs::path WriteCsv(const fs::path& dir) {
  const fs::path p = dir / "data.csv";
  std::ofstream out(p);
  out << "u,y\n";
  double y = 0.0;
  for (int t = 0; t < 200; ++t) {
    const double u = (t / 25) % 2 ? 1.0 : -1.0;
    y = 0.8 * y + 0.3 * u;
    out << u << ',' << y << '\n';
  }
  return p;
}

fs::path Fifo(const fs::path& path) {
  EXPECT_EQ(::mkfifo(path.c_str(), 0600), 0) << path;
  return path;
}

fs::path LinkToDevZero(const fs::path& path) {
  fs::create_symlink("/dev/zero", path);
  return path;
}

// A manifest of one experiment whose file is `file`.
fs::path WriteManifest(const fs::path& dir, const std::string& file) {
  const fs::path p = dir / "dataset.yaml";
  std::ofstream(p) << "format: ugv-dataset\nversion: 1\nsample_time_s: 0.1\n"
                      "inputs: [{name: u}]\noutputs: [{name: y}]\n"
                      "experiments:\n  - name: a\n    file: "
                   << file << "\n    role: estimation\n";
  return p;
}

// Row 1: 100000 nested arrays in a model file overflowed the stack after 2.8 GB.
TEST(BadInputReaders, DeeplyNestedModelFileIsRefusedNamingTheFile) {
  const fs::path dir = Scratch("nested_model");
  const fs::path model = dir / "nested.json";
  std::ofstream(model) << R"({"format":"ugv-sysid-model","foo":)" << std::string(100000, '[')
                       << std::string(100000, ']') << "}";
  const std::string expected = model.string() + ": arrays and objects nest more than 100 levels";
  const fs::path out = dir / "sim";
  ExpectOneLineError(RunUgv("simulate --mission obstacle-free --controller smc --plant " +
                            model.string() + " --out " + out.string()),
                     1, expected);
  EXPECT_FALSE(fs::exists(out));
  const fs::path plots = dir / "plots";
  ExpectOneLineError(
      RunUgv("validate --model " + model.string() + " --data " + WriteCsv(dir).string() +
             " --inputs u --outputs y --ts 0.1 --plots " + plots.string()),
      1, expected);
  EXPECT_FALSE(fs::exists(plots));
}

// Row 1, YAML: yaml-cpp bounds its own recursion; the reader turns it into one line.
TEST(BadInputReaders, DeeplyNestedYamlIsRefusedNamingTheFile) {
  const fs::path dir = Scratch("nested_yaml");
  const fs::path flow = dir / "flow.yaml", block = dir / "block.yaml";
  std::ofstream(flow) << std::string(100000, '[') << std::string(100000, ']') << "\n";
  {
    std::ofstream out(block);
    out << "obstacles: ";
    for (int i = 0; i < 100000; ++i) out << "{a: ";
    out << "1" << std::string(100000, '}') << "\n";
  }
  for (const fs::path& f : {flow, block}) {
    const Result r = RunUgv("simulate --mission " + f.string() + " --controller smc");
    ExpectOneLineError(r, 1, f.string() + ":");
    EXPECT_THAT(r.err, HasSubstr("lists and mappings nest too deeply"));
    EXPECT_LT(r.err.size(), 400u) << r.err;
  }
}

// Row 3: /dev/zero reports size 0, so the 1 GiB limit never held: 4 GB in 6 s.
TEST(BadInputReaders, DevicesAreNotRegularFilesForEveryReader) {
  const fs::path dir = Scratch("devices");
  const fs::path csv = LinkToDevZero(dir / "zero.csv");
  const fs::path model = dir / "m.json";
  std::ofstream(model) << "keep";
  ExpectOneLineError(RunUgv("identify --data " + csv.string() +
                            " --inputs u --outputs y --ts 0.1 --model arx --out " + model.string()),
                     1, "--data: '" + csv.string() + "' is a character device, not a regular file");
  EXPECT_EQ(Slurp(model), "keep");
  const fs::path manifest = WriteManifest(dir, "/dev/zero");
  ExpectOneLineError(
      RunUgv("identify --data " + manifest.string() + " --model arx --out " + model.string()), 1,
      manifest.string() +
          ":8: experiments[0]: file: '/dev/zero' is a character device, not a regular file");
  EXPECT_EQ(Slurp(model), "keep");
  ExpectOneLineError(
      RunUgv("validate --model " + LinkToDevZero(dir / "zm.json").string() + " --data " +
             WriteCsv(dir).string() + " --inputs u --outputs y --ts 0.1"),
      1, "zm.json: is a character device, not a regular file (a model file");
  ExpectOneLineError(
      RunUgv("simulate --controller smc --mission " + LinkToDevZero(dir / "zero.yaml").string()), 1,
      "zero.yaml: is a character device, not a regular file (a YAML file");
  ExpectOneLineError(RunUgv("identify --data " + LinkToDevZero(dir / "zero.mat").string() +
                            " --inputs u --outputs y --ts 0.1 --model arx --out " + model.string()),
                     1, "is a character device, not a regular file");
  EXPECT_EQ(Slurp(model), "keep");
}

// Row 5: a FIFO blocked the reader in open() forever.
TEST(BadInputReaders, FifosAreRefusedWithoutBlocking) {
  const fs::path dir = Scratch("fifos");
  const fs::path model = dir / "m.json";
  const fs::path manifest = WriteManifest(dir, Fifo(dir / "exp.csv").string());
  Result r = RunUgvBounded(
      {"identify", "--data", manifest.string(), "--model", "arx", "--out", model.string()}, dir);
  ExpectOneLineError(r, 1,
                     ":8: experiments[0]: file: '" + (dir / "exp.csv").string() +
                         "' is a FIFO, not a regular file");
  r = RunUgvBounded({"identify", "--data", Fifo(dir / "fifo.csv").string(), "--inputs", "u",
                     "--outputs", "y", "--ts", "0.1", "--model", "arx", "--out", model.string()},
                    dir);
  ExpectOneLineError(r, 1, "--data: '" + (dir / "fifo.csv").string() + "' is a FIFO");
  r = RunUgvBounded(
      {"simulate", "--controller", "smc", "--mission", Fifo(dir / "fifo.yaml").string()}, dir);
  ExpectOneLineError(r, 1, "fifo.yaml: is a FIFO, not a regular file");
  r = RunUgvBounded({"simulate", "--controller", "smc", "--mission", "obstacle-free", "--plant",
                     Fifo(dir / "fifo.json").string()},
                    dir);
  ExpectOneLineError(r, 1, "fifo.json: is a FIFO, not a regular file");
  EXPECT_FALSE(fs::exists(model));
}

// Rows 4 and 5: a signing key of /dev/zero took 4.2 GB; a FIFO hung; a directory
// was "not 64 hexadecimal characters". Every program reads keys through one function.
TEST(BadInputReaders, SigningKeysAreRegularFilesReadBoundedly) {
  const fs::path dir = Scratch("keys");
  const fs::path zero = LinkToDevZero(dir / "zero.key"), fifo = Fifo(dir / "fifo.key");
  const fs::path big = dir / "big.key";
  std::ofstream(big) << std::string(64, 'a') << std::string(300, ' ') << "\n";
  const std::vector<std::pair<fs::path, std::string>> cases = {
      {zero, "is a character device, not a regular file"},
      {fifo, "is a FIFO, not a regular file"},
      {dir, "is a directory, not a regular file"},
      {big, "more than the 256 bytes a signing key file may have"}};
  for (const auto& [key, why] : cases) {
    const std::string expected = "--signing-key " + key.string() + ": " + why;
    const Result teleop = RunUgvBounded({"teleop", "--signing-key", key.string()}, dir);
    ExpectOneLineError(teleop, 1, expected);
    const fs::path rec = dir / "rec";
    const Result record = RunUgvBounded(
        {"record", "--firmware", "--out", rec.string(), "--signing-key", key.string()}, dir);
    ExpectOneLineError(record, 1, expected);
    EXPECT_FALSE(fs::exists(rec / "dataset.yaml"));
    for (const std::string program : {"ugv-firmware", "ugv-companion"}) {
      if (!fs::exists(fs::path(UGV_BIN_DIR) / program)) continue;  // built with the ugv target set
      const std::string extra = program == "ugv-firmware"
                                    ? "--no-terminal --no-storage"
                                    : "--mission obstacle-free --controller smc";
      const Result r = RunProgram(program, extra + " --signing-key " + key.string(), dir);
      ExpectOneLineError(r, 1, program + ": error: " + expected);
    }
  }
}

// "A 300-digit number in a message": values are quoted as an excerpt.
TEST(BadInputReaders, LongValuesAreQuotedShort) {
  const fs::path dir = Scratch("long_values");
  const std::string digits(300, '7');
  const Result runs =
      RunUgv("montecarlo --mission obstacle-free --controller smc --runs " + digits);
  ExpectOneLineError(runs, 2, "--runs");
  EXPECT_THAT(runs.err, Not(HasSubstr(digits)));
  EXPECT_LT(runs.err.size(), 250u) << runs.err;
  const Result lowpass = RunUgv("identify --data " + WriteCsv(dir).string() +
                                " --inputs u --outputs y --ts 0.1 --lowpass " + digits +
                                "x --out " + (dir / "m.json").string());
  ExpectOneLineError(lowpass, 2, "--lowpass = 7777");
  EXPECT_THAT(lowpass.err, HasSubstr("(301 characters)"));
  const fs::path mission = dir / "m.yaml";
  std::string text = Slurp(kSource + "/config/missions/obstacle-free.yaml");
  const std::string goal = "goal: {x_m: 1,";
  ASSERT_NE(text.find(goal), std::string::npos);
  text.replace(text.find(goal), goal.size(), "goal: {x_m: " + digits + "x,");
  std::ofstream(mission) << text;
  const Result yaml = RunUgv("simulate --controller smc --mission " + mission.string());
  ExpectOneLineError(yaml, 1, "m.yaml");
  EXPECT_THAT(yaml.err, HasSubstr("(301 characters)"));
  EXPECT_THAT(yaml.err, Not(HasSubstr(digits)));
  const fs::path csv = dir / "cell.csv";
  std::ofstream(csv) << "u,y\n1,2\n1," << digits << "x\n";
  const Result cell =
      RunUgv("identify --data " + csv.string() +
             " --inputs u --outputs y --ts 0.1 --model arx --out " + (dir / "m.json").string());
  ExpectOneLineError(cell, 1, "cell.csv:3: column 'y'");
  EXPECT_THAT(cell.err, Not(HasSubstr(digits)));
  EXPECT_FALSE(fs::exists(dir / "m.json"));
}

}  // namespace
