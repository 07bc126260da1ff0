// The output policy: an output is never an input, whole outputs are swapped in
// at once, an existing output is kept when the result is partial.

#include "ugv/core/output_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A fresh directory of this test process.
fs::path Fresh(const std::string& name) {
  const fs::path dir = ugv::test::TempPath(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Entries of `dir` whose name holds ".tmp-" (a writer's temporary).
int Temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp-") != std::string::npos;
  return n;
}

std::string CheckError(const std::vector<ugv::NamedPath>& in,
                       const std::vector<ugv::OutputPath>& out) {
  try {
    ugv::CheckOutputsAreNotInputs(in, out);
  } catch (const ugv::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputFiles, AnOutputThatIsAnInputIsRefusedByIdentity) {
  const fs::path dir = Fresh("same");
  std::ofstream(dir / "m.yaml") << "x\n";
  fs::create_symlink(dir / "m.yaml", dir / "link.yaml");
  const std::string direct = CheckError({{"mission", (dir / "m.yaml").string()}},
                                        {{"out", (dir / "." / "m.yaml").string()}});
  EXPECT_THAT(direct, HasSubstr("out " + (dir / "." / "m.yaml").string() +
                                ": the same file as "
                                "mission "));
  EXPECT_THAT(
      CheckError({{"mission", (dir / "m.yaml").string()}}, {{"out", (dir / "link.yaml").string()}}),
      HasSubstr("the same file as mission"));
  // Another file, or one that does not exist yet, is fine.
  EXPECT_EQ(
      CheckError({{"mission", (dir / "m.yaml").string()}}, {{"out", (dir / "new.yaml").string()}}),
      "");
}

TEST(OutputFiles, AReplacedDirectoryMayNotHoldAnInput) {
  const fs::path dir = Fresh("holds");
  fs::create_directories(dir / "data");
  std::ofstream(dir / "data" / "log.bin") << "x";
  const std::string path = (dir / "data" / "log.bin").string();
  EXPECT_THAT(
      CheckError({{"logs", path}}, {{"out", dir.string(), ugv::OutputKind::kReplacedDirectory}}),
      HasSubstr("holds logs " + path));
  // A directory the command only writes files into may hold its inputs.
  EXPECT_EQ(
      CheckError({{"logs", path}}, {{"out", dir.string(), ugv::OutputKind::kDirectoryOfFiles}}),
      "");
}

TEST(OutputFiles, PartialOutputPathKeepsTheExtensionLast) {
  EXPECT_EQ(ugv::PartialOutputPath("a/m.json"), "a/m.partial.json");
  EXPECT_EQ(ugv::PartialOutputPath("settings.yaml"), "settings.partial.yaml");
  EXPECT_EQ(ugv::PartialOutputPath("out/data/"), "out/data.partial");
}

TEST(OutputFiles, OutputTargetKeepsAnExistingFile) {
  const fs::path dir = Fresh("target");
  const fs::path old = dir / "m.json";
  std::ofstream(old) << "good";
  ugv::OutputTarget existing(old.string());
  EXPECT_TRUE(existing.existed());
  EXPECT_EQ(existing.Partial(), (dir / "m.partial.json").string());
  ugv::WriteFileAtomically(existing.Partial(), "partial");
  existing.RemovePartial();
  EXPECT_FALSE(fs::exists(dir / "m.partial.json"));
  EXPECT_EQ(Read(old), "good");
  ugv::OutputTarget fresh((dir / "new.json").string());
  EXPECT_FALSE(fresh.existed());
  EXPECT_EQ(fresh.Partial(), (dir / "new.json").string());
}

TEST(OutputFiles, StagedDirectoryIsSwappedInWhole) {
  const fs::path dir = Fresh("staged");
  const fs::path target = dir / "set";
  fs::create_directories(target);
  std::ofstream(target / "old.csv") << "old";
  {
    ugv::StagedDirectory staged(target.string());
    std::ofstream(fs::path(staged.path()) / "new.csv") << "new";
    // Until the commit the target is untouched.
    EXPECT_TRUE(fs::exists(target / "old.csv"));
    EXPECT_FALSE(fs::exists(target / "new.csv"));
    staged.Commit();
  }
  EXPECT_FALSE(fs::exists(target / "old.csv"));
  EXPECT_EQ(Read(target / "new.csv"), "new");
  EXPECT_EQ(Temporaries(dir), 0);
}

TEST(OutputFiles, StagedDirectoryNotCommittedLeavesTheTargetAsItWas) {
  const fs::path dir = Fresh("abandoned");
  const fs::path target = dir / "set";
  fs::create_directories(target);
  std::ofstream(target / "old.csv") << "old";
  {
    ugv::StagedDirectory staged(target.string());
    std::ofstream(fs::path(staged.path()) / "new.csv") << "new";
  }
  EXPECT_EQ(Read(target / "old.csv"), "old");
  EXPECT_FALSE(fs::exists(target / "new.csv"));
  EXPECT_EQ(Temporaries(dir), 0);
  // A missing target is created by the commit.
  ugv::StagedDirectory fresh((dir / "new_set").string());
  fresh.Commit();
  EXPECT_TRUE(fs::is_directory(dir / "new_set"));
}

TEST(OutputFiles, StaleTemporariesOfDeadWritersAreRemoved) {
  const fs::path dir = Fresh("stale");
  // No process has pid 2^22 + 1 (above Linux's pid_max limit).
  fs::create_directories(dir / ".set.tmp-4194305-0-0");
  ugv::StagedDirectory staged((dir / "set").string());
  staged.Commit();
  EXPECT_FALSE(fs::exists(dir / ".set.tmp-4194305-0-0"));
}

TEST(OutputFiles, EnsureOutputDirectoryNamesAFileInTheWay) {
  const fs::path dir = Fresh("ensure");
  std::ofstream(dir / "file") << "x";
  try {
    ugv::EnsureOutputDirectory((dir / "file").string(), "out");
    FAIL() << "a file was taken for a directory";
  } catch (const ugv::InputError& e) {
    EXPECT_EQ(std::string(e.what()), "out " + (dir / "file").string() + ": is not a directory");
  }
  ugv::EnsureOutputDirectory((dir / "a" / "b").string(), "out");
  EXPECT_TRUE(fs::is_directory(dir / "a" / "b"));
}

TEST(OutputFiles, WriteFileAtomicallyKeepsLinksAndPermissions) {
  const fs::path dir = Fresh("atomic");
  std::ofstream(dir / "real.yaml") << "old";
  fs::permissions(dir / "real.yaml", fs::perms::owner_read | fs::perms::owner_write);
  fs::create_symlink("real.yaml", dir / "link.yaml");
  ugv::WriteFileAtomically((dir / "link.yaml").string(), "new");
  EXPECT_TRUE(fs::is_symlink(dir / "link.yaml"));
  EXPECT_EQ(Read(dir / "real.yaml"), "new");
  EXPECT_EQ(fs::status(dir / "real.yaml").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(Temporaries(dir), 0);
  // A user's file named like the old fixed temporary is not touched.
  std::ofstream(dir / "real.yaml.tmp") << "mine";
  ugv::WriteFileAtomically((dir / "real.yaml").string(), "newer");
  EXPECT_EQ(Read(dir / "real.yaml.tmp"), "mine");
}

}  // namespace
