// The input-file policy (core/files.h): regular files only, after following
// symbolic links; size limits that hold for devices; bounded reads. And the
// bounds of the decoders on top: JSON nesting depth (core/json.h), values
// quoted in messages kept short (core/text.h).

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "test_temp.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/json.h"
#include "ugv/core/text.h"
#include "ugv/core/yaml_io.h"

namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

// A fresh directory of this test process.
fs::path Dir(const std::string& name) {
  const fs::path d = ugv::test::TempPath(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The message of the InputError `f` throws ("" when it throws none).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ugv::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(InputFiles, TypesOtherThanRegularFilesAreNamed) {
  const fs::path d = Dir("types");
  const fs::path fifo = d / "fifo", zero = d / "zero.csv", file = d / "file.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", zero);
  std::ofstream(file) << "a\n1\n";
  EXPECT_EQ(ugv::NonRegularFileType(d.string()), "a directory");
  EXPECT_EQ(ugv::NonRegularFileType(zero.string()), "a character device");  // the link followed
  EXPECT_EQ(ugv::NonRegularFileType(fifo.string()), "a FIFO");
  EXPECT_EQ(ugv::NonRegularFileType(file.string()), "");
  EXPECT_EQ(ugv::NonRegularFileType((d / "missing").string()), "");
}

TEST(InputFiles, DevicesFifosAndDirectoriesAreRefusedBeforeTheyAreOpened) {
  const fs::path d = Dir("refused");
  const fs::path fifo = d / "fifo.yaml", zero = d / "zero.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", zero);
  // A FIFO would block open() until a writer comes: the test returning is the check.
  EXPECT_THAT(ErrorOf([&] { ugv::LoadYamlFile(fifo.string()); }),
              HasSubstr("fifo.yaml: is a FIFO, not a regular file (a YAML file must be one)"));
  EXPECT_THAT(ErrorOf([&] { ugv::CsvTable::Read(zero.string()); }),
              HasSubstr("zero.csv: is a character device, not a regular file"));
  EXPECT_THAT(ErrorOf([&] { ugv::ReadInputFile(d.string(), 100, "a file"); }),
              HasSubstr("is a directory"));
  EXPECT_THAT(ErrorOf([&] { ugv::RequireRegularFile(fifo.string(), "manifest: file"); }),
              HasSubstr("manifest: file: '" + fifo.string() + "' is a FIFO, not a regular file"));
}

TEST(InputFiles, ReadsAreBoundedAndMissingFilesAreLeftToTheReader) {
  const fs::path d = Dir("bounded");
  std::ofstream(d / "ten") << "0123456789";
  EXPECT_EQ(ugv::ReadInputFile((d / "ten").string(), 10, "a file").value(), "0123456789");
  EXPECT_THAT(ErrorOf([&] { ugv::ReadInputFile((d / "ten").string(), 9, "a key"); }),
              HasSubstr("more than the 9 bytes a key may have"));
  EXPECT_FALSE(ugv::ReadInputFile((d / "missing").string(), 10, "a file").has_value());
  EXPECT_EQ(ErrorOf([&] { ugv::CheckInputFile((d / "missing").string(), 10, "a file"); }), "");
}

TEST(JsonDepth, NestingPastTheLimitIsRefusedWhileParsing) {
  // 100000 levels once overflowed the stack (and took gigabytes) after parsing.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_THAT(ErrorOf([&] { ugv::ParseJson(deep, "m.json"); }),
              HasSubstr("m.json: arrays and objects nest more than 100 levels deep"));
  const int n = ugv::kMaxJsonDepth;
  EXPECT_NO_THROW(ugv::ParseJson(std::string(n, '[') + std::string(n, ']'), "ok.json"));
  EXPECT_THAT(
      ErrorOf([&] { ugv::ParseJson(std::string(n + 1, '[') + std::string(n + 1, ']'), "x.json"); }),
      HasSubstr("nest more than"));
  std::string objects;
  for (int i = 0; i <= n; ++i) objects += "{\"a\":";
  objects += "1" + std::string(n + 1, '}');
  EXPECT_THAT(ErrorOf([&] { ugv::ParseJson(objects, "o.json"); }), HasSubstr("nest more than"));
}

TEST(JsonDepth, QuotedTokensInParseErrorsAreShort) {
  const std::string digits(300, '9');
  const std::string overflow = ErrorOf([&] { ugv::ParseJson("[1" + digits + "e999]", "n.json"); });
  EXPECT_THAT(overflow, AllOf(HasSubstr("n.json: a number is not a finite number"),
                              HasSubstr("(305 characters)"), Not(HasSubstr(digits))));
  const std::string bad = ErrorOf([&] { ugv::ParseJson("[" + digits + "x]", "b.json"); });
  EXPECT_THAT(bad, AllOf(HasSubstr("b.json: not valid JSON"), Not(HasSubstr(digits))));
  EXPECT_LT(bad.size(), 300u);
}

TEST(Excerpt, LongValuesAreCutWithTheirLength) {
  EXPECT_EQ(ugv::Excerpt("1e5"), "1e5");
  const std::string forty(ugv::kMaxEchoedChars, '7');
  EXPECT_EQ(ugv::Excerpt(forty), forty);
  EXPECT_EQ(ugv::Excerpt(forty + "8"), forty + "\u2026 (41 characters)");
  // A UTF-8 sequence across the cut is not split.
  const std::string utf8 = std::string(ugv::kMaxEchoedChars - 1, 'a') + "\u00e9\u00e9";
  EXPECT_EQ(ugv::Excerpt(utf8),
            std::string(ugv::kMaxEchoedChars - 1, 'a') + "\u2026 (41 characters)");
}

TEST(Excerpt, ReadersQuoteAtMostTheExcerpt) {
  const std::string digits(300, '1');
  EXPECT_THAT(ErrorOf([&] { ugv::ParseDouble(digits + "x", "--lowpass"); }),
              AllOf(HasSubstr("--lowpass: '1111"), HasSubstr("(301 characters)' is not a number"),
                    Not(HasSubstr(digits))));
  const fs::path d = Dir("echo");
  std::ofstream(d / "cell.csv") << "u,y\n1," << digits << "x\n";
  const ugv::CsvTable t = ugv::CsvTable::Read((d / "cell.csv").string());
  EXPECT_THAT(ErrorOf([&] { t.Numbers("y"); }),
              AllOf(HasSubstr("cell.csv:2: column 'y'"), Not(HasSubstr(digits))));
  std::ofstream(d / "n.yaml") << "timeout_s: " << digits << "x\n";
  const ugv::YamlMap map(ugv::LoadYamlFile((d / "n.yaml").string()), "n.yaml");
  EXPECT_THAT(ErrorOf([&] { map.Number("timeout_s"); }),
              AllOf(HasSubstr("expected a number, got '1111"), Not(HasSubstr(digits))));
}

}  // namespace
