#pragma once
// Child processes for `ugv sitl` (POSIX): spawn with redirected output, wait
// with a deadline, stop politely then firmly.

#include <atomic>
#include <string>
#include <vector>

namespace ugv::cli {

class ChildProcess {
 public:
  /// Starts `argv` (argv[0] is a path) with stdout and stderr appended to the given files
  /// ("" = inherit). Throws InputError when it cannot start.
  ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
               const std::string& stderr_path);
  ~ChildProcess();  ///< kills the process if it still runs
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// Waits up to timeout_s; true when it exited (exit_status() is then valid).
  /// Returns false early when `interrupt` is set (e.g. InterruptScope::flag()).
  bool Wait(double timeout_s, const std::atomic<bool>* interrupt = nullptr);
  /// SIGTERM, up to grace_s to exit, then SIGKILL. Returns true when it stopped within the grace.
  bool Stop(double grace_s);
  /// SIGKILL at once (a crash, as far as the peers can tell).
  void Kill();
  bool running() const { return running_; }
  int exit_status() const { return status_; }  ///< exit code, or 128 + signal
  int pid() const { return pid_; }

 private:
  int pid_ = -1;
  bool running_ = false;
  int status_ = -1;
};

/// The directory holding the running executable (for sibling binaries).
std::string ExecutableDir();

}  // namespace ugv::cli
