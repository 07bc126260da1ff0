#pragma once
// Helpers shared by the reader fuzz targets: the readers take file paths, so
// each input is written to a file in a per-process directory (removed at
// exit) under $UGV_FUZZ_TMPDIR, else /dev/shm (in memory) when writable, else
// /tmp; and their errors are sorted by kind.
//
// Bad input must end in ugv::InputError (core/error.h). Other std::exception
// types are tolerated by default (some third-party parsers throw their own),
// but with UGV_FUZZ_STRICT=1 in the environment they abort, and so do the
// round-trip checks some targets make, so that such policy gaps can be hunted
// separately from crashes.

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <typeinfo>

#include "ugv/core/error.h"

namespace ugv::fuzz {

inline bool Strict() {
  static const bool strict = [] {
    const char* s = std::getenv("UGV_FUZZ_STRICT");
    return s != nullptr && s[0] == '1';
  }();
  return strict;
}

/// The per-process scratch directory, created on first use.
inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    // In memory when possible: a file write per input on a disk costs more
    // than most inputs take to parse.
    const char* env = std::getenv("UGV_FUZZ_TMPDIR");
    std::filesystem::path base = env != nullptr                    ? env
                                 : ::access("/dev/shm", W_OK) == 0 ? "/dev/shm"
                                                                   : "/tmp";
    // Directories of processes that died without their atexit (a crash, a
    // timeout, a fork-mode child) are removed here.
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(base, ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("ugv-fuzz-", 0) != 0) continue;
      const long pid = std::strtol(n.c_str() + 9, nullptr, 10);
      if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
        std::filesystem::remove_all(e.path(), ec);
      }
    }
    std::filesystem::path p = base / ("ugv-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    static const std::filesystem::path keep = p;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(keep, ec);
    });
    return p;
  }();
  return dir;
}

/// Writes `bytes` to ScratchDir()/name (replacing it) and returns the path.
inline std::string WriteScratch(const std::string& name, const std::uint8_t* data,
                                std::size_t size) {
  const std::string path = (ScratchDir() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    std::perror(path.c_str());
    std::abort();
  }
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}
inline std::string WriteScratch(const std::string& name, std::string_view text) {
  return WriteScratch(name, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

/// Runs `f`; InputError is the expected answer to bad input, another
/// std::exception aborts in strict mode. Returns whether `f` completed.
template <class F>
bool Expect(const char* what, F&& f) {
  try {
    f();
    return true;
  } catch (const InputError&) {
    return false;
  } catch (const std::exception& e) {
    if (Strict()) {
      std::fprintf(stderr, "%s: %s instead of ugv::InputError: %s\n", what, typeid(e).name(),
                   e.what());
      std::abort();
    }
    return false;
  }
}

/// A check that holds for every input; aborts (a finding) only in strict mode.
inline void StrictCheck(bool ok, const char* what) {
  if (!ok && Strict()) {
    std::fprintf(stderr, "strict check failed: %s\n", what);
    std::abort();
  }
}

}  // namespace ugv::fuzz
