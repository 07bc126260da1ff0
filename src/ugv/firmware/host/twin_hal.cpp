#include "ugv/firmware/host/twin_hal.h"

#include <unistd.h>

namespace ugv::firmware::host {

// --- Wiring. ---

HostHal::HostHal(const HostHalOptions& o)
    : clock_(o.time_scale),
      world_(
          LoadTwinParams(o.twin_params_path.empty() ? DefaultTwinParamsPath() : o.twin_params_path),
          o.seed, clock_),
      pwm_(world_),
      encoders_(world_),
      imu_(world_),
      mag_(world_),
      truth_(world_),
      storage_(o.storage_dir),
      socket_(o.udp_local, o.udp_remote),
      publish_truth_(o.truth) {
  if (o.terminal) terminal_ = std::make_unique<FdShellIo>(STDIN_FILENO, STDOUT_FILENO, false);
  if (o.shell_port >= 0) shell_server_ = std::make_unique<TcpShellServer>(o.shell_port);
}

Hal HostHal::hal() {
  Hal h;
  h.clock = &clock_;
  h.pwm = &pwm_;
  h.encoders = &encoders_;
  h.imu = &imu_;
  h.magnetometer = &mag_;
  h.storage = &storage_;
  h.socket = &socket_;
  h.platform = &platform_;
  h.terminal = terminal_.get();
  h.shell_server = shell_server_.get();
  h.truth = publish_truth_ ? &truth_ : nullptr;
  return h;
}

}  // namespace ugv::firmware::host
