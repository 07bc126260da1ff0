#include "process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>
#include <utility>

#include "ugv/core/error.h"

namespace ugv::cli {

namespace {

// The child between fork and exec: async-signal-safe calls only (the parent may
// have threads). Never returns; on failure it reports errno on `report_fd`.
[[noreturn]] void ExecChild(char* const* argv, const char* stdout_path, const char* stderr_path,
                            pid_t parent, int report_fd) {
  int e = 0;
  // End with the parent however it ends (kill -9 too). A parent gone before the
  // prctl call is seen by getppid: the child was already handed to another.
  if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || ::getppid() != parent) ::_exit(127);
  ::setpgid(0, 0);  // its own group: Stop and Kill reach whatever it starts
  // stdin is never the terminal (a group that is not in the foreground may not read
  // it); O_CLOEXEC: only the dup2 copies (0, 1, 2) reach the program.
  const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (in < 0 || ::dup2(in, 0) < 0) e = errno;
  for (const auto& [fd, path] : {std::pair{1, stdout_path}, std::pair{2, stderr_path}}) {
    if (e != 0 || path == nullptr) continue;
    const int out = ::open(path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (out < 0 || ::dup2(out, fd) < 0) e = errno;
  }
  if (e == 0) {
    ::execv(argv[0], argv);
    e = errno;
  }
  const ssize_t w = ::write(report_fd, &e, sizeof(e));
  static_cast<void>(w);
  ::_exit(127);
}

}  // namespace

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& stdout_path,
                           const std::string& stderr_path) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // The exec's failure comes back through a pipe that a successful exec closes.
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0)
    throw InputError(fmt::format("cannot start {}: {}", argv[0], std::strerror(errno)));
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ == 0) {
    ::close(report[0]);
    ExecChild(args.data(), stdout_path.empty() ? nullptr : stdout_path.c_str(),
              stderr_path.empty() ? nullptr : stderr_path.c_str(), parent, report[1]);
  }
  const int fork_errno = errno;
  ::close(report[1]);
  if (pid_ < 0) {
    ::close(report[0]);
    throw InputError(fmt::format("cannot start {}: {}", argv[0], std::strerror(fork_errno)));
  }
  ::setpgid(pid_, pid_);  // also here: the group exists whichever runs first
  running_ = true;
  int child_errno = 0;
  ssize_t n;
  do {
    n = ::read(report[0], &child_errno, sizeof(child_errno));
  } while (n < 0 && errno == EINTR);
  ::close(report[0]);
  if (n == static_cast<ssize_t>(sizeof(child_errno))) {
    Wait(5.0);
    throw InputError(fmt::format("cannot start {}: {}", argv[0], std::strerror(child_errno)));
  }
}

void ChildProcess::Signal(int signo) {
  // The child's group (itself and what it started); the child alone if it has none yet.
  if (::kill(-pid_, signo) != 0) ::kill(pid_, signo);
}

ChildProcess::~ChildProcess() {
  if (running_) Kill();
}

bool ChildProcess::Wait(double timeout_s, const std::atomic<bool>* interrupt) {
  if (!running_) return true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int st = 0;
    const pid_t r = waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      running_ = false;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) return false;
    if (interrupt != nullptr && interrupt->load()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

bool ChildProcess::Stop(double grace_s) {
  if (!running_) return true;
  Signal(SIGTERM);
  if (Wait(grace_s)) return true;
  Kill();
  return false;
}

void ChildProcess::Kill() {
  if (!running_) return;
  Signal(SIGKILL);
  Wait(5.0);
}

std::string ExecutableDir() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path().string();
}

}  // namespace ugv::cli
