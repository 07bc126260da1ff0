// Temporary files for tests. ctest runs every test as its own process, several at once,
// and GoogleTest's TempDir() is one directory for all of them: a fixed file name there is
// written by two tests at the same time. These paths are private to the test process.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace ugv::test {

// TempDir()/ugv_test_<pid>/, created on first use.
inline std::string TempDirOfThisProcess() {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("ugv_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

// TempDirOfThisProcess()/name.
inline std::string TempPath(const std::string& name) {
  return (std::filesystem::path(TempDirOfThisProcess()) / name).string();
}

}  // namespace ugv::test
