#pragma once
// The host HAL: the firmware's hardware implemented on the digital twin
// (software in the loop) and POSIX (storage directory, UDP, TCP shell,
// /proc for thread statistics).
//
// The twin advances in real time: every sensor read first integrates the twin
// from the previous read to now with the PWM last written (reads within 1 ms
// share one sample), so sensing, actuation and the twin stay consistent
// without a thread of their own.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "ugv/firmware/hal.h"
#include "ugv/mavlink/signing.h"
#include "ugv/model/twin.h"

namespace ugv::firmware::host {

class HostClock final : public Clock {
 public:
  std::int64_t MonotonicUs() override;
  std::uint64_t UnixUs() override;
  void SleepUntilUs(std::int64_t monotonic_us) override;
};

enum class SensorKind { kEncoders, kImu, kMagnetometer };

/// The simulated robot shared by the HAL parts below.
class TwinWorld {
 public:
  TwinWorld(TwinParams params, std::uint64_t seed, Clock& clock);
  void SetPwm(double left_us, double right_us);
  /// Integrates the twin up to now and returns a copy of its sensors and truth.
  void Sample(TwinSensors* sensors, TwinTruth* truth);
  /// Fault injection for tests: an offline sensor's reads fail.
  void SetOffline(SensorKind kind, bool offline);
  bool offline(SensorKind kind) const;
  const TwinParams& params() const { return twin_.params(); }

 private:
  Clock& clock_;
  mutable std::mutex mutex_;
  DevastatorTwin twin_;
  double pwm_left_us_ = 0.0, pwm_right_us_ = 0.0;
  std::int64_t last_us_ = 0;
  std::atomic<bool> offline_[3] = {false, false, false};
};

class TwinPwm final : public PwmOut {
 public:
  explicit TwinPwm(TwinWorld& w) : w_(w) {}
  bool Write(double left_us, double right_us) override;
 private:
  TwinWorld& w_;
};
class TwinEncoders final : public Encoders {
 public:
  explicit TwinEncoders(TwinWorld& w) : w_(w) {}
  bool Read(EncoderReading& out) override;
 private:
  TwinWorld& w_;
};
class TwinImu final : public Imu {
 public:
  explicit TwinImu(TwinWorld& w) : w_(w) {}
  bool Read(ImuReading& out) override;
 private:
  TwinWorld& w_;
};
class TwinMagnetometer final : public Magnetometer {
 public:
  explicit TwinMagnetometer(TwinWorld& w) : w_(w) {}
  bool Read(MagReading& out) override;
 private:
  TwinWorld& w_;
};
class TwinTruthSource final : public TruthSource {
 public:
  explicit TwinTruthSource(TwinWorld& w) : w_(w) {}
  bool Read(TruthReading& out) override;
 private:
  TwinWorld& w_;
};

/// Why `dir` cannot be the storage directory, or "" when it can: it must not be
/// empty, the root directory or (also after resolving symbolic links) one of the
/// system directories /proc /sys /dev /etc /usr /bin /sbin /lib /boot /run or
/// inside them.
std::string StorageDirProblem(const std::string& dir);
/// The system directories StorageDirProblem refuses (with everything inside).
inline constexpr const char* kSystemDirs[] = {"/proc", "/sys", "/dev", "/etc", "/usr", "/bin",
                                              "/sbin", "/lib", "/boot", "/run"};

/// The "SD card": a directory (created when missing; StorageDirProblem decides
/// which directories may be one). File names are plain names; anything with a
/// path separator or starting with '.' is refused. A name that is a symbolic link
/// is read (and listed) only when it resolves to a regular file inside the
/// directory; files are never written or appended through a symbolic link.
class DirectoryStorage final : public Storage {
 public:
  explicit DirectoryStorage(std::string dir) : dir_(std::move(dir)) {}
  bool Mount(std::string* reason) override;
  std::vector<FileInfo> List() override;
  using Storage::ReadFile;
  bool ReadFile(std::string_view name, std::string* content, std::string* reason) override;
  bool WriteFileAtomic(std::string_view name, std::string_view content) override;
  bool Remove(std::string_view name) override;
  int OpenAppend(std::string_view name) override;
  bool Append(int handle, std::span<const char> bytes) override;
  void Close(int handle) override;
  const std::string& dir() const { return dir_; }

 private:
  std::string Path(std::string_view name) const;
  /// The file `name` stands for: itself, or the target of a symbolic link when that
  /// lies inside the directory; "" (reason set) otherwise.
  std::string Resolve(std::string_view name, std::string* reason) const;
  std::string dir_;
};

/// "HOST:PORT" (IPv4) parsed; throws InputError naming `what` when malformed.
struct SocketAddress {
  std::string host;
  int port = 0;
};
SocketAddress ParseSocketAddress(const std::string& text, const std::string& what);

/// Reads a MAVLink signing secret: a file holding the 32-byte key as 64 hex characters.
/// Throws InputError "--signing-key FILE: ..." when it cannot be opened or parsed.
ugv::mavlink::SecretKey ReadSigningKeyFile(const std::string& path);

class UdpSocket final : public DatagramSocket {
 public:
  /// Binds `local` and sends to `remote`; throws InputError when impossible.
  UdpSocket(const SocketAddress& local, const SocketAddress& remote);
  ~UdpSocket() override;
  bool Send(std::span<const std::uint8_t> datagram) override;
  long Receive(std::span<std::uint8_t> buffer, int timeout_ms) override;
  int local_port() const { return local_port_; }

 private:
  int fd_ = -1;
  int local_port_ = 0;
  std::array<std::uint8_t, 16> remote_{};  // sockaddr_in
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

/// Everything of the host HAL in one object, wired to a Hal.
struct HostHalOptions {
  std::string twin_params_path;  ///< empty: the bundled default
  std::uint64_t seed = 1;
  std::string storage_dir = "ugv_storage";
  SocketAddress udp_local{"127.0.0.1", 14556};
  SocketAddress udp_remote{"127.0.0.1", 14550};
  int shell_port = -1;           ///< -1: no TCP shell; 0: any free port
  bool terminal = false;         ///< shell on stdin/stdout
  bool truth = true;             ///< publish the twin's ground truth
};

class HostHal {
 public:
  explicit HostHal(const HostHalOptions& o);
  Hal hal();
  TwinWorld& world() { return world_; }
  DirectoryStorage& storage() { return storage_; }
  UdpSocket& socket() { return socket_; }
  TcpShellServer* shell_server() { return shell_server_.get(); }

 private:
  HostClock clock_;
  TwinWorld world_;
  TwinPwm pwm_;
  TwinEncoders encoders_;
  TwinImu imu_;
  TwinMagnetometer mag_;
  TwinTruthSource truth_;
  DirectoryStorage storage_;
  UdpSocket socket_;
  LinuxPlatform platform_;
  std::unique_ptr<FdShellIo> terminal_;
  std::unique_ptr<TcpShellServer> shell_server_;
  bool publish_truth_;
};

}  // namespace ugv::firmware::host
