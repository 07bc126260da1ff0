#pragma once
// Running the `ugv` executable from tests: exit status, stdout and stderr.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ugv::testing_cli {

#if defined(__SANITIZE_ADDRESS__)
#define UGV_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UGV_TEST_ASAN 1
#endif
#endif
/// True under AddressSanitizer: its shadow memory and the quarantine of freed blocks
/// make address-space limits and peak-memory figures of a process meaningless.
#ifdef UGV_TEST_ASAN
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif

namespace fs = std::filesystem;

struct Result {
  int status;  ///< exit status, or 128 + signal
  std::string out;
  std::string err;
};

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A scratch folder of this test process (ctest runs the tests of a binary as parallel processes).
inline fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ugv_cli_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// The data flags of a bundled benchmark record of uEst/yEst and uVal/yVal columns
/// (data/benchmarks: "cascaded_tanks/dataBenchmark.csv" at 4 s, the DC motor at 1 s).
inline std::string BenchmarkArgs(const std::string& file, double ts) {
  const std::string t = std::string(UGV_SOURCE_DIR) + "/data/benchmarks/" + file;
  return "--data " + t + " --inputs uEst --outputs yEst --ts " + std::to_string(ts) +
         " --val-data " + t + " --val-inputs uVal --val-outputs yVal";
}
inline std::string TankArgs() { return BenchmarkArgs("cascaded_tanks/dataBenchmark.csv", 4.0); }

inline int DecodeStatus(int raw) {
  if (WIFEXITED(raw)) return WEXITSTATUS(raw);
  if (WIFSIGNALED(raw)) return 128 + WTERMSIG(raw);
  return -1;
}

/// Runs `ugv ARGS` through the shell (ARGS may hold quoting and redirections).
inline Result RunUgv(const std::string& args) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("ugv_cli_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv " + args + " >" + out + " 2>" + err;
  const int raw = std::system(cmd.c_str());
  return {DecodeStatus(raw), Slurp(out), Slurp(err)};
}

inline int Lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

/// Polls `done` every 20 ms until it holds or `timeout_s` passes.
inline bool WaitFor(const std::function<bool()>& done, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

/// True once process `pid` catches `signo` (its handler is installed): read
/// from the SigCgt mask of /proc/PID/status.
inline bool Catches(pid_t pid, int signo) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("SigCgt:", 0) == 0) {
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      return (mask >> (signo - 1)) & 1ull;
    }
  return false;
}

/// A program (`argv[0]` a path) as a child process with stdout/stderr in files, for
/// signal and multi-process tests; killed by the destructor unless it ended.
class ChildProgram {
 public:
  ChildProgram(const std::vector<std::string>& argv, const fs::path& dir)
      : out_(dir / "stdout"), err_(dir / "stderr") {
    fs::create_directories(dir);
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<std::string> all = argv;
      std::vector<char*> args;
      for (auto& a : all) args.push_back(a.data());
      args.push_back(nullptr);
      if (!freopen(out_.c_str(), "w", stdout) || !freopen(err_.c_str(), "w", stderr)) _exit(127);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ChildProgram(const ChildProgram&) = delete;
  ChildProgram& operator=(const ChildProgram&) = delete;
  ~ChildProgram() {
    if (pid_ > 0 && status_ < 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  pid_t pid() const { return pid_; }
  /// Waits for the exit; returns the status (128 + signal), -1 after `timeout_s`.
  int Wait(double timeout_s) {
    WaitFor(
        [&] {
          int raw = 0;
          if (waitpid(pid_, &raw, WNOHANG) == pid_) status_ = DecodeStatus(raw);
          return status_ >= 0;
        },
        timeout_s);
    return status_;
  }
  std::string out() const { return Slurp(out_); }
  std::string err() const { return Slurp(err_); }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  int status_ = -1;
};

inline std::vector<std::string> UgvArgv(const std::vector<std::string>& args) {
  std::vector<std::string> all = {std::string(UGV_BIN_DIR) + "/ugv"};
  all.insert(all.end(), args.begin(), args.end());
  return all;
}

/// `ugv ARGS...` as a child process.
class UgvProcess : public ChildProgram {
 public:
  UgvProcess(const std::vector<std::string>& args, const fs::path& dir)
      : ChildProgram(UgvArgv(args), dir) {}
};

/// The result is one error line holding `where`, with exit status `status`.
inline void ExpectOneLineError(const Result& r, int status, const std::string& where) {
  EXPECT_EQ(r.status, status) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(where), std::string::npos) << "expected '" << where << "' in " << r.err;
}

}  // namespace ugv::testing_cli
