#include "ugv/firmware/host/twin_hal.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>

#include "ugv/core/error.h"

namespace ugv::firmware::host {

// --- The twin. ---

TwinWorld::TwinWorld(TwinParams params, std::uint64_t seed, Clock& clock)
    : clock_(clock), twin_(std::move(params), seed) {
  last_us_ = clock_.MonotonicUs();
}

void TwinWorld::SetPwm(double left_us, double right_us) {
  std::lock_guard lock(mutex_);
  pwm_left_us_ = left_us;
  pwm_right_us_ = right_us;
}

void TwinWorld::Sample(TwinSensors* sensors, TwinTruth* truth) {
  std::lock_guard lock(mutex_);
  const std::int64_t now = clock_.MonotonicUs();
  if (now - last_us_ >= 1000) {
    // A stalled process must not integrate one huge step.
    const double dt = std::min(0.2, static_cast<double>(now - last_us_) * 1e-6);
    twin_.Step(pwm_left_us_, pwm_right_us_, dt);
    last_us_ = now;
  }
  if (sensors) *sensors = twin_.sensors();
  if (truth) *truth = twin_.truth();
}

void TwinWorld::SetOffline(SensorKind kind, bool off) { offline_[static_cast<int>(kind)].store(off); }
bool TwinWorld::offline(SensorKind kind) const { return offline_[static_cast<int>(kind)].load(); }

bool TwinPwm::Write(double left_us, double right_us) {
  w_.SetPwm(left_us, right_us);
  return true;
}

bool TwinEncoders::Read(EncoderReading& out) {
  if (w_.offline(SensorKind::kEncoders)) return false;
  TwinSensors s;
  w_.Sample(&s, nullptr);
  out.left_counts = s.encoder_left_counts;
  out.right_counts = s.encoder_right_counts;
  out.left_rad_s = s.encoder_speed.left_rad_s;
  out.right_rad_s = s.encoder_speed.right_rad_s;
  out.counts_per_rev = w_.params().encoder_counts_per_rev;
  return true;
}

bool TwinImu::Read(ImuReading& out) {
  if (w_.offline(SensorKind::kImu)) return false;
  TwinSensors s;
  w_.Sample(&s, nullptr);
  for (int i = 0; i < 3; ++i) {
    out.gyro_rad_s[i] = s.gyro_rad_s[i];
    out.accel_m_s2[i] = s.accel_m_s2[i];
  }
  return true;
}

bool TwinMagnetometer::Read(MagReading& out) {
  if (w_.offline(SensorKind::kMagnetometer)) return false;
  TwinSensors s;
  w_.Sample(&s, nullptr);
  for (int i = 0; i < 3; ++i) out.field_ut[i] = s.mag_ut[i];
  return true;
}

bool TwinTruthSource::Read(TruthReading& out) {
  TwinTruth t;
  w_.Sample(nullptr, &t);
  out.x_m = t.pose.x_m;
  out.y_m = t.pose.y_m;
  out.psi_rad = t.pose.psi_rad;
  out.v_m_s = t.twist.v_m_s;
  out.omega_rad_s = t.twist.omega_rad_s;
  out.omega_left_rad_s = t.wheels.left_rad_s;
  out.omega_right_rad_s = t.wheels.right_rad_s;
  return true;
}

// --- Wiring. ---

HostHal::HostHal(const HostHalOptions& o)
    : clock_(o.time_scale),
      world_(LoadTwinParams(o.twin_params_path.empty() ? DefaultTwinParamsPath() : o.twin_params_path),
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
