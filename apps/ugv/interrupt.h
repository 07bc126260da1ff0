#pragma once
// The exit-code contract of every `ugv` subcommand (docs/cli.md) and the
// SIGINT/SIGTERM handling of the long-running ones.

#include <atomic>
#include <csignal>

namespace ugv::cli {

/// Exit statuses of `ugv` (documented once, in docs/cli.md).
enum ExitCode : int {
  kExitOk = 0,     ///< the command did what it was asked
  kExitError = 1,  ///< bad input (file, value, model) or a failure to run; one line on stderr
  kExitUsage = 2,  ///< the command line itself is wrong (unknown flag, bad value)
  kExitMissionFailed =
      3,  ///< a mission ran but did not reach its goal (`sitl`; `simulate`/`compare` --strict)
  kExitInterrupted = 128,  ///< + signal number: stopped by SIGINT (130), SIGTERM (143) or
                           ///< SIGHUP (129), partial results kept
};

/// While alive, SIGINT, SIGTERM and SIGHUP (the terminal closed) set a flag
/// instead of killing the process (the previous handlers come back at
/// destruction). Long commands poll `flag()` and stop cleanly, keeping what they
/// have done.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  /// Set once a signal has arrived (pass it to the core's `interrupt`/`stop` options).
  static const std::atomic<bool>* flag();
  static bool requested() { return flag()->load(); }
  /// The signal that arrived (SIGINT, SIGTERM or SIGHUP), 0 when none.
  static int signal_number();
  /// 128 + the signal number.
  static int exit_code() { return kExitInterrupted + signal_number(); }

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  struct sigaction old_hup_ {};
};

}  // namespace ugv::cli
