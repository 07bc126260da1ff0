#pragma once
// The host HAL: the firmware's hardware implemented on the digital twin (software
// in the loop; this file) and POSIX (posix_hal.h), with the UDP link of io/, wired
// into one Hal by HostHal.
//
// The twin advances in real time: every sensor read first integrates the twin
// from the previous read to now with the PWM last written (reads within 1 ms
// share one sample), so sensing, actuation and the twin stay consistent
// without a thread of their own.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "ugv/firmware/hal.h"
#include "ugv/firmware/host/posix_hal.h"
#include "ugv/io/udp_socket.h"
#include "ugv/model/twin.h"

namespace ugv::firmware::host {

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

/// Everything of the host HAL in one object, wired to a Hal.
struct HostHalOptions {
  std::string twin_params_path;  ///< empty: the bundled default
  std::uint64_t seed = 1;
  std::string storage_dir = "ugv_storage";
  io::SocketAddress udp_local{"127.0.0.1", 14556};
  io::SocketAddress udp_remote{"127.0.0.1", 14550};
  int shell_port = -1;           ///< -1: no TCP shell; 0: any free port
  bool terminal = false;         ///< shell on stdin/stdout
  bool truth = true;             ///< publish the twin's ground truth
  double time_scale = 1.0;       ///< HostClock: K times faster than real time, [1, 64]
};

class HostHal {
 public:
  explicit HostHal(const HostHalOptions& o);
  Hal hal();
  TwinWorld& world() { return world_; }
  DirectoryStorage& storage() { return storage_; }
  io::UdpSocket& socket() { return socket_; }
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
  io::UdpSocket socket_;
  LinuxPlatform platform_;
  std::unique_ptr<FdShellIo> terminal_;
  std::unique_ptr<TcpShellServer> shell_server_;
  bool publish_truth_;
};

}  // namespace ugv::firmware::host
