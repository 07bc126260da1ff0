// Strict YAML reading: duplicate keys, size bound, file and line in messages.

#include "ugv/core/yaml_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"

namespace {

namespace fs = std::filesystem;

std::string LoadError(const std::string& name, const std::string& text) {
  const fs::path p = ugv::test::TempPath(name);
  std::ofstream(p) << text;
  try {
    ugv::LoadYamlFile(p.string());
  } catch (const ugv::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlIo, DuplicateKeysAreErrorsNamingBothLines) {
  EXPECT_THAT(LoadError("dup_top.yaml", "a: 1\nb: 2\na: 3\n"),
              ::testing::HasSubstr("dup_top.yaml:3: duplicate key 'a' (first given at line 1)"));
  // Nested mappings, and mappings inside sequences.
  EXPECT_THAT(LoadError("dup_nested.yaml", "goal:\n  x_m: 1\n  x_m: 2\n"),
              ::testing::HasSubstr(":3: duplicate key 'x_m'"));
  EXPECT_THAT(LoadError("dup_seq.yaml", "list:\n  - {x: 1, x: 2}\n"),
              ::testing::HasSubstr("duplicate key 'x'"));
  EXPECT_EQ(LoadError("ok.yaml", "a: 1\nb: {a: 2}\nc: [{a: 1}, {a: 2}]\n"), "");
  // Keys are names: a list or mapping as a key is refused with its line.
  EXPECT_THAT(LoadError("map_key.yaml", "a: 1\n? [x, y]\n: 2\n"),
              ::testing::HasSubstr("map_key.yaml:2: a key must be a plain name"));
}

TEST(YamlIo, OversizedAndDirectoryInputsAreRefusedBeforeParsing) {
  const fs::path big = ugv::test::TempPath("big.yaml");
  {
    std::ofstream out(big);
    const std::string line = "# " + std::string(1022, 'x') + "\n";
    for (unsigned long long n = 0; n <= ugv::kMaxYamlFileBytes / 1024; ++n) out << line;
  }
  EXPECT_THROW(
      {
        try {
          ugv::LoadYamlFile(big.string());
        } catch (const ugv::InputError& e) {
          EXPECT_THAT(e.what(), ::testing::HasSubstr("a YAML file may have"));
          throw;
        }
      },
      ugv::InputError);
  fs::remove(big);
  EXPECT_THROW(ugv::LoadYamlFile(::testing::TempDir()), ugv::InputError);
}

TEST(FileNames, SafeFileStemHasNoSeparatorOrDotDot) {
  EXPECT_EQ(ugv::SafeFileStem("../../escaped"), "escaped");
  EXPECT_EQ(ugv::SafeFileStem("a..b"), "a_b");
  EXPECT_EQ(ugv::SafeFileStem(".."), "unnamed");
  EXPECT_EQ(ugv::SafeFileStem(""), "unnamed");
  EXPECT_EQ(ugv::SafeFileStem("/etc/passwd"), "etc_passwd");
  EXPECT_EQ(ugv::SafeFileStem("obstacle-free_smc.v2"), "obstacle-free_smc.v2");
  EXPECT_EQ(ugv::SafeFileStem("a b\\c"), "a_b_c");
  for (const std::string s : {"../x", "..", "a/../b", "./.", "~/x"}) {
    const std::string stem = ugv::SafeFileStem(s);
    EXPECT_EQ(stem.find('/'), std::string::npos) << s;
    EXPECT_EQ(stem.find(".."), std::string::npos) << s;
    EXPECT_NE(stem.front(), '.') << s;
  }
}

}  // namespace
