#pragma once
// Hardware abstraction layer of the firmware (docs/firmware.md): everything the core
// needs from the board and the OS. The host build implements it on the
// digital twin and POSIX (host/twin_hal.h, host/posix_hal.h); a microcontroller port (Mbed OS on
// the K64F) would implement these interfaces and reuse the core unchanged. Besides the HAL, the
// core uses only the C++ standard library (threads, mutexes, atomics), which Mbed OS also provides.
//
// Real-time reads (sensors, PWM, clock) must not allocate or block.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/io/datagram.h"

namespace ugv::firmware {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time [µs] since an arbitrary origin.
  virtual std::int64_t MonotonicUs() = 0;
  /// Wall-clock UNIX time [µs] (for signing timestamps).
  virtual std::uint64_t UnixUs() = 0;
  virtual void SleepUntilUs(std::int64_t monotonic_us) = 0;
  /// The real (wall-clock) length of `duration_us` of this clock, for waits that the
  /// OS times (a condition variable's timeout): the same on a board; shorter for a
  /// host clock that runs faster than real time (ugv-firmware --time-scale).
  virtual std::int64_t RealDurationUs(std::int64_t duration_us) const { return duration_us; }
};

/// H-bridge PWM: signed pulse width per side [µs], |pwm| <= period (docs/conventions.md).
class PwmOut {
 public:
  virtual ~PwmOut() = default;
  virtual bool Write(double left_us, double right_us) = 0;
};

struct EncoderReading {
  std::int64_t left_counts = 0, right_counts = 0;
  double left_rad_s = 0.0, right_rad_s = 0.0;  ///< count difference over the last period
  double counts_per_rev = 0.0;
};
class Encoders {
 public:
  virtual ~Encoders() = default;
  virtual bool Read(EncoderReading& out) = 0;  ///< false = sensor offline
};

struct ImuReading {
  double gyro_rad_s[3] = {0, 0, 0};
  double accel_m_s2[3] = {0, 0, 0};
};
class Imu {
 public:
  virtual ~Imu() = default;
  virtual bool Read(ImuReading& out) = 0;
};

struct MagReading {
  double field_ut[3] = {0, 0, 0};
};
class Magnetometer {
 public:
  virtual ~Magnetometer() = default;
  virtual bool Read(MagReading& out) = 0;
};

struct FileInfo {
  std::string name;
  std::uint64_t size_bytes = 0;
};

/// The "SD card": a flat directory of files. Files are plain names; a name that is
/// a symbolic link is followed only when it leads to a file inside the storage.
class Storage {
 public:
  virtual ~Storage() = default;
  /// Checks presence and makes the storage usable; false with a reason naming the path.
  virtual bool Mount(std::string* reason) = 0;
  virtual std::vector<FileInfo> List() = 0;
  /// Reads a whole file; false when it cannot, with the reason in `reason` when not
  /// null ("no such file in the storage", a refused symbolic link, ...).
  virtual bool ReadFile(std::string_view name, std::string* content, std::string* reason) = 0;
  bool ReadFile(std::string_view name, std::string* content) {
    return ReadFile(name, content, nullptr);
  }
  /// Replaces a file atomically (a crash leaves the old or the new content).
  virtual bool WriteFileAtomic(std::string_view name, std::string_view content) = 0;
  virtual bool Remove(std::string_view name) = 0;
  /// CreateNew's answer for a name that is taken.
  static constexpr int kNameTaken = -2;
  /// Creates a new file for appending: a handle >= 0, kNameTaken when a file (or
  /// a link) of that name exists, or -1. An existing file is never appended to:
  /// it may be another writer's.
  virtual int CreateNew(std::string_view name) = 0;
  /// Appends all bytes in one write, so a killed process leaves whole records.
  virtual bool Append(int handle, std::span<const char> bytes) = 0;
  virtual void Close(int handle) = 0;
};

/// The link to the companion (UDP on the host, a UART on a microcontroller).
using DatagramSocket = io::DatagramSocket;

/// The longest shell line [bytes, without its newline]: a longer one is not a command.
inline constexpr std::size_t kMaxShellLineBytes = 4096;

/// A terminal of the shell (stdin/stdout or a TCP client).
class ShellIo {
 public:
  virtual ~ShellIo() = default;
  virtual void Write(std::string_view text) = 0;
  enum class ReadStatus { kLine, kTooLong, kTimeout, kClosed };
  /// Waits up to timeout_ms for a full line (without the newline). A line longer
  /// than kMaxShellLineBytes is dropped whole, up to and including its newline, and
  /// reported once as kTooLong when that newline arrives: none of its bytes ever
  /// reach a command, and the line after it is read normally.
  virtual ReadStatus ReadLine(std::string* line, int timeout_ms) = 0;
  /// True when any input (a key) arrived within timeout_ms; consumes it. A closed
  /// terminal counts as a key (it ends repeating commands).
  virtual bool KeyPressed(int timeout_ms) = 0;
  /// Whether the other end closed the terminal.
  virtual bool closed() const = 0;
};

/// Accepts shell clients (the loopback TCP port on the host).
class ShellServer {
 public:
  virtual ~ShellServer() = default;
  /// Waits up to timeout_ms for a client; nullptr on timeout.
  virtual std::unique_ptr<ShellIo> Accept(int timeout_ms) = 0;
};

struct ThreadStat {
  std::string name;
  long tid = 0;
  double cpu_s = 0.0;  ///< user + system time consumed
};

/// OS services for the shell's `top`, `info`, `thread`.
class Platform {
 public:
  virtual ~Platform() = default;
  /// Registers the calling thread under `name` (and names it for the OS).
  virtual void RegisterThread(std::string_view name) = 0;
  virtual void UnregisterThread() = 0;
  /// Best effort: real-time scheduling for the calling thread (1..99, higher
  /// first); false when the OS refuses (then the thread runs at normal priority).
  virtual bool RequestRealtime(int priority) = 0;
  virtual std::vector<ThreadStat> Threads() = 0;
  virtual std::string HardwareInfo() = 0;  ///< CPU, OS, RAM, multi-line
  virtual std::uint64_t ResidentBytes() = 0;
};

/// Ground truth of a simulated robot (software in the loop only).
struct TruthReading {
  double x_m = 0, y_m = 0, psi_rad = 0, v_m_s = 0, omega_rad_s = 0;
  double omega_left_rad_s = 0, omega_right_rad_s = 0;
};
class TruthSource {
 public:
  virtual ~TruthSource() = default;
  virtual bool Read(TruthReading& out) = 0;
};

/// The board as the firmware core sees it. Optional parts may be null.
struct Hal {
  Clock* clock = nullptr;
  PwmOut* pwm = nullptr;
  Encoders* encoders = nullptr;
  Imu* imu = nullptr;
  Magnetometer* magnetometer = nullptr;
  Storage* storage = nullptr;
  DatagramSocket* socket = nullptr;
  Platform* platform = nullptr;
  ShellIo* terminal = nullptr;          ///< optional
  ShellServer* shell_server = nullptr;  ///< optional
  TruthSource* truth = nullptr;         ///< optional (SITL)
};

}  // namespace ugv::firmware
