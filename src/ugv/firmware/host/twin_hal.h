#pragma once
// The host HAL: the firmware's hardware implemented on the digital twin (software
// in the loop; ../twin_devices.h, shared with the emulated microcontroller) and
// POSIX (posix_hal.h), with the UDP link of io/, wired into one Hal by HostHal.

#include <cstdint>
#include <memory>
#include <string>

#include "ugv/firmware/hal.h"
#include "ugv/firmware/host/posix_hal.h"
#include "ugv/firmware/twin_devices.h"
#include "ugv/io/udp_socket.h"
#include "ugv/model/twin.h"

namespace ugv::firmware::host {

using firmware::SensorKind;
using firmware::TwinEncoders;
using firmware::TwinImu;
using firmware::TwinMagnetometer;
using firmware::TwinPwm;
using firmware::TwinTruthSource;
using firmware::TwinWorld;

/// Everything of the host HAL in one object, wired to a Hal.
struct HostHalOptions {
  std::string twin_params_path;  ///< empty: the bundled default
  std::uint64_t seed = 1;
  std::string storage_dir = "ugv_storage";
  io::SocketAddress udp_local{"127.0.0.1", 14556};
  io::SocketAddress udp_remote{"127.0.0.1", 14550};
  int shell_port = -1;      ///< -1: no TCP shell; 0: any free port
  bool terminal = false;    ///< shell on stdin/stdout
  bool truth = true;        ///< publish the twin's ground truth
  double time_scale = 1.0;  ///< HostClock: K times faster than real time, [1, 64]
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
