#pragma once
// Child processes of `ugv` (sitl, demo; Linux): spawn with redirected output,
// wait with a deadline, stop politely then firmly. A child never outlives its
// parent: it gets SIGTERM when the thread that started it ends, however the
// process ends (prctl PR_SET_PDEATHSIG, also kill -9), and it leads a process
// group of its own that Stop and Kill signal as a whole. Its stdin is /dev/null.

#include <atomic>
#include <string>
#include <vector>

namespace ugv::cli {

class ChildProcess {
 public:
  /// Starts `argv` (argv[0] is a path) with stdout and stderr appended to the given files
  /// ("" = inherit). Throws InputError when it cannot start (naming argv[0] and why).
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
  void Signal(int signo);
  int pid_ = -1;
  bool running_ = false;
  int status_ = -1;
};

/// The directory holding the running executable (for sibling binaries).
std::string ExecutableDir();

}  // namespace ugv::cli
