// The `ugv` executable as a user runs it: exit codes, one-line errors, help,
// and the byte-for-byte reproduction of the committed default dataset.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_util.h"
#include "test_temp.h"
#include "ugv/sysid/data/manifest.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using namespace ugv::testing_cli;

TEST(Cli, HelpListsCommands) {
  const Result r = RunUgv("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("record"));
  EXPECT_THAT(r.out, HasSubstr("demo"));
}

TEST(Cli, VersionIsTheProjectVersion) {
  // ugv-firmware and ugv-companion answer --version with the same version.
  const Result r = RunUgv("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, std::string("ugv ") + UGV_VERSION + "\n");
  EXPECT_EQ(r.err, "");
}

// The subcommand names listed by `ugv --help`.
std::vector<std::string> ListedCommands() {
  std::istringstream help(RunUgv("--help").out);
  std::vector<std::string> names;
  bool in_list = false;
  for (std::string line; std::getline(help, line);) {
    if (line.rfind("Subcommands:", 0) == 0) {
      in_list = true;
    } else if (in_list && line.size() > 2 && line[0] == ' ') {
      names.push_back(line.substr(2, line.find(' ', 2) - 2));
    }
  }
  return names;
}

TEST(Cli, EveryCommandHasHelp) {
  const auto commands = ListedCommands();
  EXPECT_GE(commands.size(), 2u);
  for (const std::string& cmd : commands) {
    const Result r = RunUgv(cmd + " --help");
    EXPECT_EQ(r.status, 0) << cmd;
    EXPECT_THAT(r.out, HasSubstr("--")) << cmd;
  }
}

TEST(Cli, UnknownFlagIsOneLineErrorAndNonZero) {
  const Result r = RunUgv("record --out /tmp/x --bogus 3");
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--bogus"));
}

TEST(Cli, MissingRequiredFlagIsOneLineError) {
  const Result r = RunUgv("record");
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("--out"));
}

TEST(Cli, BadTwinFileIsOneLineErrorNamingIt) {
  const fs::path bad = fs::path(ugv::test::TempPath("bad_twin.yaml"));
  std::ofstream(bad) << "power:\n  supply_voltage_v: -3\n";
  const Result r =
      RunUgv("record --out " + ugv::test::TempPath("never") + " --twin " + bad.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("bad_twin.yaml"));
  EXPECT_THAT(r.err, HasSubstr("supply_voltage_v"));
}

TEST(Cli, RecordRefusesToOverwriteADataset) {
  const fs::path dir = fs::path(ugv::test::TempPath("ugv_rec_twice"));
  fs::remove_all(dir);
  ASSERT_EQ(RunUgv("record --samples 20 --out " + dir.string()).status, 0);
  const std::string before = Slurp(dir / "dataset.yaml");
  const Result r = RunUgv("record --samples 30 --out " + dir.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("--force"));
  EXPECT_EQ(Slurp(dir / "dataset.yaml"), before);  // nothing already written is lost
}

TEST(Cli, RecordReproducesTheDefaultDatasetByteForByte) {
  const fs::path golden = fs::path(UGV_SOURCE_DIR) / "data/devastator";
  const ugv::Manifest m = ugv::LoadManifest((golden / "dataset.yaml").string());
  ASSERT_TRUE(m.has_seed);
  const fs::path dir = fs::path(ugv::test::TempPath("ugv_rec_golden"));
  fs::remove_all(dir);
  const Result r = RunUgv("record --out " + dir.string() + " --seed " + std::to_string(m.seed));
  ASSERT_EQ(r.status, 0) << r.err;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(golden)) {
    const fs::path name = entry.path().filename();
    if (name == "README.md") continue;
    ++files;
    ASSERT_TRUE(fs::exists(dir / name)) << name;
    EXPECT_TRUE(Slurp(entry.path()) == Slurp(dir / name)) << name << " differs";
  }
  int produced = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    produced += entry.path().filename() != "README.md";
  EXPECT_EQ(files, produced);
  EXPECT_EQ(files, 12);  // 11 experiments + the manifest
}

}  // namespace
