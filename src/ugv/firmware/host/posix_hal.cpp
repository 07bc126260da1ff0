#include "ugv/firmware/host/posix_hal.h"

#include <arpa/inet.h>
#include <dirent.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "ugv/core/error.h"

namespace ugv::firmware::host {

// --- Clock. ---

namespace {
std::int64_t RawMonotonicUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}
}  // namespace

HostClock::HostClock(double time_scale) : scale_(time_scale), origin_us_(RawMonotonicUs()) {
  if (!(time_scale >= 1.0 && time_scale <= 64.0))
    throw InputError(fmt::format("time scale {} must be in [1, 64]", time_scale));
}
std::int64_t HostClock::MonotonicUs() {
  const std::int64_t raw = RawMonotonicUs();
  if (scale_ == 1.0) return raw;
  return origin_us_ + static_cast<std::int64_t>(static_cast<double>(raw - origin_us_) * scale_);
}
std::int64_t HostClock::RealDurationUs(std::int64_t duration_us) const {
  return scale_ == 1.0 ? duration_us
                       : static_cast<std::int64_t>(static_cast<double>(duration_us) / scale_);
}
std::uint64_t HostClock::UnixUs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000 +
         static_cast<std::uint64_t>(ts.tv_nsec / 1000);
}
void HostClock::SleepUntilUs(std::int64_t t_us) {
  if (scale_ != 1.0) t_us = origin_us_ + RealDurationUs(t_us - origin_us_);
  timespec ts{};
  ts.tv_sec = t_us / 1'000'000;
  ts.tv_nsec = (t_us % 1'000'000) * 1000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// --- Storage. ---

namespace {
bool ValidName(std::string_view name) {
  return !name.empty() && name.size() < 200 && name.front() != '.' &&
         name.find('/') == std::string_view::npos && name.find('\0') == std::string_view::npos;
}
}  // namespace

std::string StorageDirProblem(const std::string& dir) {
  namespace fs = std::filesystem;
  if (dir.empty()) return "the storage directory must be a path, not empty";
  std::error_code ec;
  const fs::path absolute = fs::absolute(dir, ec);
  if (ec) return fmt::format("cannot resolve the path: {}", ec.message());
  const fs::path lexical = absolute.lexically_normal();
  // Symbolic links in the existing part of the path are resolved too.
  fs::path canonical = fs::weakly_canonical(absolute, ec);
  if (ec) canonical = lexical;
  const fs::path candidates[] = {lexical, canonical.lexically_normal()};
  for (std::size_t i = 0; i < std::size(candidates); ++i) {
    std::string s = candidates[i].string();
    while (s.size() > 1 && s.back() == '/') s.pop_back();
    const std::string via = i == 0 ? "" : fmt::format("resolves to '{}', ", s);
    if (s == "/" || s.empty())
      return fmt::format("refused: {}the root directory cannot be the storage", via);
    for (const std::string_view sys : kSystemDirs) {
      if (s == sys ||
          (s.size() > sys.size() && s.compare(0, sys.size(), sys) == 0 && s[sys.size()] == '/')) {
        return fmt::format(
            "refused: {}inside the system directory {} (choose a directory of its own, "
            "e.g. ugv_storage)",
            via, sys);
      }
    }
  }
  return "";
}

std::string DirectoryStorage::Path(std::string_view name) const {
  return dir_ + "/" + std::string(name);
}

bool DirectoryStorage::Mount(std::string* reason) {
  auto fail = [&](std::string why) {
    if (reason) *reason = std::move(why);
    return false;
  };
  if (const std::string problem = StorageDirProblem(dir_); !problem.empty()) {
    return fail(fmt::format("path '{}': {}", dir_, problem));
  }
  struct stat st {};
  if (stat(dir_.c_str(), &st) != 0) {
    if (mkdir(dir_.c_str(), 0755) != 0) {
      return fail(fmt::format("path '{}' cannot be created: {}", dir_, std::strerror(errno)));
    }
  } else if (!S_ISDIR(st.st_mode)) {
    return fail(fmt::format("path '{}' is not a directory", dir_));
  }
  if (access(dir_.c_str(), W_OK | R_OK | X_OK) != 0) {
    return fail(fmt::format("path '{}' is not a writable directory", dir_));
  }
  return Lock(reason);
}

DirectoryStorage::~DirectoryStorage() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

bool DirectoryStorage::Lock(std::string* reason) {
  in_use_elsewhere_ = false;
  if (lock_fd_ >= 0) return true;
  auto fail = [&](std::string why) {
    if (reason) *reason = std::move(why);
    return false;
  };
  const std::string path = Path(".lock");
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0)
    return fail(
        fmt::format("path '{}': cannot open its lock file .lock: {}", dir_, std::strerror(errno)));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    char pid[24] = {};
    const ssize_t n = ::pread(fd, pid, sizeof(pid) - 1, 0);
    ::close(fd);
    if (e != EWOULDBLOCK)
      return fail(fmt::format("path '{}': cannot lock .lock: {}", dir_, std::strerror(e)));
    in_use_elsewhere_ = true;
    const long holder = n > 0 ? std::strtol(pid, nullptr, 10) : 0;
    return fail(fmt::format("storage '{}' is in use by another firmware (pid {})", dir_,
                            holder > 0 ? std::to_string(holder) : std::string("unknown")));
  }
  // The holder's pid, for the message of the next one that tries ("pid unknown" without).
  const std::string pid = fmt::format("{}\n", ::getpid());
  const bool pid_noted = ::ftruncate(fd, 0) == 0 && ::pwrite(fd, pid.data(), pid.size(), 0) ==
                                                        static_cast<ssize_t>(pid.size());
  static_cast<void>(pid_noted);
  lock_fd_ = fd;
  return true;
}

std::string DirectoryStorage::Resolve(std::string_view name, std::string* reason) const {
  auto fail = [&](const char* why) {
    if (reason) *reason = why;
    return std::string();
  };
  if (!ValidName(name)) return fail("no such file in the storage");
  const std::string path = Path(name);
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) return fail("no such file in the storage");
  if (!S_ISLNK(st.st_mode)) {
    if (!S_ISREG(st.st_mode)) return fail("not a regular file");
    return path;
  }
  char dir_real[PATH_MAX], target[PATH_MAX];
  if (!realpath(dir_.c_str(), dir_real)) return fail("no such file in the storage");
  if (!realpath(path.c_str(), target)) return fail("refused: a symbolic link to nothing");
  const std::string_view t(target), d(dir_real);
  const bool inside = t.size() > d.size() + 1 && t.compare(0, d.size(), d) == 0 &&
                      t[d.size()] == '/' && t.find('/', d.size() + 1) == std::string_view::npos;
  if (!inside) return fail("refused: a symbolic link leading out of the storage directory");
  if (stat(target, &st) != 0 || !S_ISREG(st.st_mode)) return fail("not a regular file");
  return target;
}

std::vector<FileInfo> DirectoryStorage::List() {
  std::vector<FileInfo> out;
  DIR* d = opendir(dir_.c_str());
  if (!d) return out;
  while (dirent* e = readdir(d)) {
    // Only what `cat` would show: regular files, and links to files of the storage.
    const std::string file = Resolve(e->d_name, nullptr);
    struct stat st {};
    if (!file.empty() && stat(file.c_str(), &st) == 0) {
      out.push_back({e->d_name, static_cast<std::uint64_t>(st.st_size)});
    }
  }
  closedir(d);
  std::sort(out.begin(), out.end(),
            [](const FileInfo& a, const FileInfo& b) { return a.name < b.name; });
  return out;
}

bool DirectoryStorage::ReadFile(std::string_view name, std::string* content, std::string* reason) {
  const std::string file = Resolve(name, reason);
  if (file.empty()) return false;
  // The resolved path has no symbolic link left: O_NOFOLLOW refuses one swapped in since.
  // Resolve() refused other types; O_NONBLOCK and fstat: a FIFO put in the file's place
  // since cannot block the reader in open().
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) {
    if (reason) *reason = errno == ELOOP ? "refused: a symbolic link" : std::strerror(errno);
    return false;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    if (reason) *reason = "not a regular file";
    ::close(fd);
    return false;
  }
  std::string data;
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      if (reason) *reason = std::strerror(errno);
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    data.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  *content = std::move(data);
  return true;
}

bool DirectoryStorage::WriteFileAtomic(std::string_view name, std::string_view content) {
  if (!ValidName(name)) return false;
  std::string tmp_name = ".";
  tmp_name.append(name.data(), name.size());
  tmp_name.append(".tmp");
  const std::string tmp = Path(tmp_name);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) return false;
  const bool ok =
      ::write(fd, content.data(), content.size()) == static_cast<ssize_t>(content.size()) &&
      ::fsync(fd) == 0;
  ::close(fd);
  return ok && std::rename(tmp.c_str(), Path(name).c_str()) == 0;
}

bool DirectoryStorage::Remove(std::string_view name) {
  return ValidName(name) && ::unlink(Path(name).c_str()) == 0;
}

int DirectoryStorage::CreateNew(std::string_view name) {
  if (!ValidName(name)) return -1;
  // O_EXCL: a name that exists, even as a (dangling) symbolic link, is never opened.
  const int fd = ::open(Path(name).c_str(),
                        O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC | O_NOFOLLOW, 0644);
  return fd < 0 && errno == EEXIST ? kNameTaken : fd;
}

bool DirectoryStorage::Append(int handle, std::span<const char> bytes) {
  // One write() per batch of whole lines: the kernel holds the data once
  // write returns, so a killed process loses nothing already appended.
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(handle, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

void DirectoryStorage::Close(int handle) { ::close(handle); }

// --- Shell terminals. ---

FdShellIo::FdShellIo(int in_fd, int out_fd, bool owns) : in_(in_fd), out_(out_fd), owns_(owns) {}
FdShellIo::~FdShellIo() {
  if (owns_) {
    ::close(in_);
    if (out_ != in_) ::close(out_);
  }
}

void FdShellIo::Write(std::string_view text) {
  std::lock_guard lock(write_mutex_);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::send(out_, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == ENOTSOCK) {
      const ssize_t w = ::write(out_, text.data() + done, text.size() - done);
      if (w <= 0) return;
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

bool FdShellIo::Fill(int timeout_ms) {
  if (closed_) return false;
  pollfd p{in_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) return false;
  char buf[512];
  const ssize_t n = ::read(in_, buf, sizeof(buf));
  if (n <= 0) {
    if (n < 0 && errno == EINTR) return false;
    closed_ = true;
    return false;
  }
  pending_.append(buf, static_cast<std::size_t>(n));
  return true;
}

ShellIo::ReadStatus FdShellIo::ReadLine(std::string* line, int timeout_ms) {
  for (;;) {
    const std::size_t nl = pending_.find('\n');
    if (nl != std::string::npos) {
      const bool too_long = discarding_ || nl > kMaxShellLineBytes;
      if (!too_long) *line = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      discarding_ = false;
      return too_long ? ReadStatus::kTooLong : ReadStatus::kLine;
    }
    if (pending_.size() > kMaxShellLineBytes) {
      // Too long already: drop what came and everything up to the line's newline.
      pending_.clear();
      discarding_ = true;
    }
    if (!Fill(timeout_ms)) return closed_ ? ReadStatus::kClosed : ReadStatus::kTimeout;
  }
}

bool FdShellIo::KeyPressed(int timeout_ms) {
  if (!pending_.empty() || Fill(timeout_ms)) {
    pending_.clear();
    return true;
  }
  return closed_;  // a closed terminal ends a repeating command too
}

TcpShellServer::TcpShellServer(int port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw InputError(fmt::format("shell socket: {}", std::strerror(errno)));
  const int one = 1;
  setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0 || ::listen(fd_, 4) != 0) {
    const int e = errno;
    ::close(fd_);
    throw InputError(
        fmt::format("shell port {}: cannot listen on 127.0.0.1: {}", port, std::strerror(e)));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

TcpShellServer::~TcpShellServer() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<ShellIo> TcpShellServer::Accept(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return nullptr;
  const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (c < 0) return nullptr;
  // An answer and the prompt after it are separate small writes: without this
  // the prompt waits for the client's delayed acknowledgement (~40 ms).
  const int one = 1;
  setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  return std::make_unique<FdShellIo>(c, c, true);
}

// --- Platform. ---

void LinuxPlatform::RegisterThread(std::string_view name) {
  const std::string n(name.substr(0, 15));
  pthread_setname_np(pthread_self(), n.c_str());
  std::lock_guard lock(mutex_);
  threads_[static_cast<long>(::syscall(SYS_gettid))] = std::string(name);
}

void LinuxPlatform::UnregisterThread() {
  std::lock_guard lock(mutex_);
  threads_.erase(static_cast<long>(::syscall(SYS_gettid)));
}

bool LinuxPlatform::RequestRealtime(int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

std::vector<ThreadStat> LinuxPlatform::Threads() {
  std::map<long, std::string> copy;
  {
    std::lock_guard lock(mutex_);
    copy = threads_;
  }
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  std::vector<ThreadStat> out;
  for (const auto& [tid, name] : copy) {
    ThreadStat t;
    t.name = name;
    t.tid = tid;
    std::ifstream in(fmt::format("/proc/self/task/{}/stat", tid));
    std::string stat;
    std::getline(in, stat);
    // Fields after the ")" of the command name: state is field 3, utime 14, stime 15.
    const std::size_t rp = stat.rfind(')');
    if (rp != std::string::npos) {
      std::istringstream ss(stat.substr(rp + 2));
      std::string f;
      std::vector<std::string> fields;
      while (ss >> f) fields.push_back(f);
      if (fields.size() > 12) t.cpu_s = (std::stod(fields[11]) + std::stod(fields[12])) / tick;
    }
    out.push_back(t);
  }
  return out;
}

std::string LinuxPlatform::HardwareInfo() {
  utsname u{};
  uname(&u);
  std::string cpu = "unknown CPU";
  std::ifstream ci("/proc/cpuinfo");
  for (std::string line; std::getline(ci, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  std::string mem_total = "?", mem_avail = "?";
  std::ifstream mi("/proc/meminfo");
  for (std::string line; std::getline(mi, line);) {
    if (line.rfind("MemTotal:", 0) == 0) mem_total = line.substr(9);
    if (line.rfind("MemAvailable:", 0) == 0) mem_avail = line.substr(13);
  }
  auto trim = [](std::string s) {
    s.erase(0, s.find_first_not_of(' '));
    return s;
  };
  return fmt::format(
      "hardware: host (software in the loop on the Devastator digital twin)\n"
      "cpu: {} x {}\nos: {} {} {}\nram: total {}, available {}\n",
      std::thread::hardware_concurrency(), cpu, u.sysname, u.release, u.machine, trim(mem_total),
      trim(mem_avail));
}

std::uint64_t LinuxPlatform::ResidentBytes() {
  std::ifstream in("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  in >> size >> resident;
  return resident * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace ugv::firmware::host
