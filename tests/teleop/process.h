#pragma once
// Helpers of the end-to-end tests: child processes with redirected stdio, free
// loopback UDP ports, scratch directories and files.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ugv/io/udp_socket.h"

namespace ugv::teleop_test {

namespace fs = std::filesystem;

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline fs::path ScratchDir(const std::string& tag) {
  const fs::path p =
      fs::temp_directory_path() / ("ugv_teleop_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

using ugv::io::FreeUdpPort;

inline bool WaitUntil(const std::function<bool()>& pred, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

/// A child process; stdin from a file or a pipe we hold, stdout/stderr to files.
/// The destructor kills (SIGKILL) and reaps it if it still runs.
class Child {
 public:
  /// stdin_file empty: stdin is a pipe (see WriteStdin/CloseStdin).
  Child(const std::vector<std::string>& argv, const fs::path& stdout_file,
        const fs::path& stderr_file, const std::string& stdin_file = "") {
    int pipe_fds[2] = {-1, -1};
    if (stdin_file.empty() && ::pipe(pipe_fds) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      const int in = stdin_file.empty() ? pipe_fds[0] : ::open(stdin_file.c_str(), O_RDONLY);
      const int out = ::open(stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = ::open(stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(in, 0);
      ::dup2(out, 1);
      ::dup2(err, 2);
      if (pipe_fds[1] >= 0) ::close(pipe_fds[1]);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (pipe_fds[0] >= 0) ::close(pipe_fds[0]);
    stdin_ = pipe_fds[1];
  }
  ~Child() {
    CloseStdin();
    if (running()) Kill(SIGKILL);
    Wait(5.0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  void WriteStdin(const std::string& bytes) {
    if (stdin_ >= 0) (void)!::write(stdin_, bytes.data(), bytes.size());
  }
  void CloseStdin() {
    if (stdin_ >= 0) ::close(stdin_);
    stdin_ = -1;
  }
  void Kill(int sig) {
    if (pid_ > 0 && !reaped_) ::kill(pid_, sig);
  }
  bool running() {
    Poll();
    return pid_ > 0 && !reaped_;
  }
  /// Waits for the exit; returns the exit status, 128 + signal, or -1 on timeout.
  int Wait(double timeout_s) {
    WaitUntil([this] { return !running(); }, timeout_s);
    if (!reaped_) return -1;
    return status_;
  }

 private:
  void Poll() {
    if (pid_ <= 0 || reaped_) return;
    int raw = 0;
    if (::waitpid(pid_, &raw, WNOHANG) == pid_) {
      reaped_ = true;
      status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    }
  }
  pid_t pid_ = -1;
  int stdin_ = -1;
  bool reaped_ = false;
  int status_ = -1;
};

/// A calibration file matching the twin's default magnetometer distortion, so
/// a test that is not about calibration can arm at once (same values as
/// tests/firmware/rig.h).
inline void WriteTwinCalibration(const fs::path& storage_dir) {
  fs::create_directories(storage_dir);
  std::ofstream(storage_dir / "mag_calibration.json")
      << R"({"hard_iron_ut":[11.0,-7.0],"soft_iron_correction":[0.911780,-0.070137,-0.070137,1.102152],)"
      << R"("field_ut":22.955})";
}

/// The real firmware on loopback: MAVLink in on `fw_port`, telemetry to `gcs_port`.
struct FirmwareProcess {
  FirmwareProcess(const fs::path& dir, int fw_port, int gcs_port, double link_timeout_s = 0.5)
      : child({std::string(UGV_BIN_DIR) + "/ugv-firmware", "--udp-local",
               "127.0.0.1:" + std::to_string(fw_port), "--udp-remote",
               "127.0.0.1:" + std::to_string(gcs_port), "--storage", (dir / "storage").string(),
               "--shell-port", "0", "--no-terminal", "--link-timeout",
               std::to_string(link_timeout_s)},
              dir / "firmware.out", dir / "firmware.err", "/dev/null") {}
  ~FirmwareProcess() { Stop(); }
  int Stop() {
    if (!child.running()) return child.Wait(0);
    child.Kill(SIGTERM);
    return child.Wait(5.0);
  }
  Child child;
};

/// One row of the firmware's actuation log (actuation_NNNN.csv).
struct ActuationRow {
  double time_s, pwm_left_us, pwm_right_us;
  std::string state;  ///< "SYS_RUN_MANUAL", ...
  int armed;
};

inline std::vector<ActuationRow> ReadActuationLog(const fs::path& storage) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(storage)) {
    if (e.path().filename().string().rfind("actuation_", 0) == 0) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<ActuationRow> rows;
  for (const auto& f : files) {
    std::istringstream in(Slurp(f));
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      ActuationRow r{};
      char state[32] = {};
      if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%31[A-Z_],%d", &r.time_s, &r.pwm_left_us,
                      &r.pwm_right_us, state, &r.armed) == 5) {
        r.state = state;
        rows.push_back(r);
      }
    }
  }
  return rows;
}

}  // namespace ugv::teleop_test
