#pragma once
// The POSIX half of the host HAL (docs/firmware.md, "The host build"): the clock,
// the storage directory (the "SD card"), shell terminals (stdin/stdout and a
// loopback TCP port) and Linux's thread statistics. The twin half (the simulated
// motors and sensors) is twin_hal.h; the UDP link is io/udp_socket.h.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ugv/firmware/hal.h"

namespace ugv::firmware::host {

/// CLOCK_MONOTONIC, or with time_scale K > 1 a clock running K times faster from
/// its creation on (a simulator's speed factor: the twin and every period and
/// timeout of the firmware run K times faster than real time; docs/firmware.md,
/// "Faster than real time"). UnixUs (signing timestamps) stays real time.
class HostClock final : public Clock {
 public:
  explicit HostClock(double time_scale = 1.0);
  std::int64_t MonotonicUs() override;
  std::uint64_t UnixUs() override;
  void SleepUntilUs(std::int64_t monotonic_us) override;
  std::int64_t RealDurationUs(std::int64_t duration_us) const override;
  double time_scale() const { return scale_; }

 private:
  double scale_;
  std::int64_t origin_us_;  ///< CLOCK_MONOTONIC at creation: the scaled clock's fixed point
};

/// Why `dir` cannot be the storage directory, or "" when it can: it must not be
/// empty, the root directory or (also after resolving symbolic links) one of the
/// system directories /proc /sys /dev /etc /usr /bin /sbin /lib /boot /run or
/// inside them.
std::string StorageDirProblem(const std::string& dir);
/// The system directories StorageDirProblem refuses (with everything inside).
inline constexpr const char* kSystemDirs[] = {"/proc", "/sys",  "/dev", "/etc",  "/usr",
                                              "/bin",  "/sbin", "/lib", "/boot", "/run"};

/// The "SD card": a directory (created when missing; StorageDirProblem decides
/// which directories may be one). File names are plain names; anything with a
/// path separator or starting with '.' is refused. A name that is a symbolic link
/// is read (and listed) only when it resolves to a regular file inside the
/// directory; files are never written or appended through a symbolic link.
///
/// One firmware at a time: Mount takes an exclusive flock(2) on DIR/.lock (which
/// holds the owner's pid) and keeps it while this object lives; the kernel drops
/// it when the process ends, however it ends. A storage locked by another process
/// does not mount ("storage 'DIR' is in use by another firmware (pid N)").
class DirectoryStorage final : public Storage {
 public:
  explicit DirectoryStorage(std::string dir) : dir_(std::move(dir)) {}
  ~DirectoryStorage() override;
  DirectoryStorage(const DirectoryStorage&) = delete;
  DirectoryStorage& operator=(const DirectoryStorage&) = delete;
  bool Mount(std::string* reason) override;
  /// Whether the last Mount failed because another process holds the storage.
  bool in_use_elsewhere() const { return in_use_elsewhere_; }
  std::vector<FileInfo> List() override;
  using Storage::ReadFile;
  bool ReadFile(std::string_view name, std::string* content, std::string* reason) override;
  bool WriteFileAtomic(std::string_view name, std::string_view content) override;
  bool Remove(std::string_view name) override;
  int CreateNew(std::string_view name) override;
  bool Append(int handle, std::span<const char> bytes) override;
  void Close(int handle) override;
  const std::string& dir() const { return dir_; }

 private:
  std::string Path(std::string_view name) const;
  /// The file `name` stands for: itself, or the target of a symbolic link when that
  /// lies inside the directory; "" (reason set) otherwise.
  std::string Resolve(std::string_view name, std::string* reason) const;
  bool Lock(std::string* reason);
  std::string dir_;
  int lock_fd_ = -1;
  bool in_use_elsewhere_ = false;
};

/// A shell terminal on a pair of file descriptors (stdin/stdout, or a socket).
class FdShellIo final : public ShellIo {
 public:
  FdShellIo(int in_fd, int out_fd, bool owns);
  ~FdShellIo() override;
  void Write(std::string_view text) override;
  ReadStatus ReadLine(std::string* line, int timeout_ms) override;
  bool KeyPressed(int timeout_ms) override;
  bool closed() const override { return closed_; }

 private:
  bool Fill(int timeout_ms);  // false on timeout; sets closed_
  int in_, out_;
  bool owns_;
  bool closed_ = false;
  bool discarding_ = false;  ///< inside a line longer than kMaxShellLineBytes
  std::string pending_;
  std::mutex write_mutex_;
};

/// Shell over TCP on 127.0.0.1:port (port 0 = pick one; see port()).
class TcpShellServer final : public ShellServer {
 public:
  explicit TcpShellServer(int port);
  ~TcpShellServer() override;
  std::unique_ptr<ShellIo> Accept(int timeout_ms) override;
  int port() const { return port_; }

 private:
  int fd_ = -1;
  int port_ = 0;
};

class LinuxPlatform final : public Platform {
 public:
  void RegisterThread(std::string_view name) override;
  void UnregisterThread() override;
  bool RequestRealtime(int priority) override;
  std::vector<ThreadStat> Threads() override;
  std::string HardwareInfo() override;
  std::uint64_t ResidentBytes() override;

 private:
  std::mutex mutex_;
  std::map<long, std::string> threads_;
};

}  // namespace ugv::firmware::host
