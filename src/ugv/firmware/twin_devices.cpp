#include "ugv/firmware/twin_devices.h"

#include <algorithm>
#include <mutex>
#include <numbers>

namespace ugv::firmware {

// --- The twin. ---

TwinWorld::TwinWorld(TwinParams params, std::uint64_t seed, Clock& clock)
    : clock_(clock), twin_(std::move(params), seed) {
  last_us_ = clock_.MonotonicUs();
}

void TwinWorld::SetPwm(double left_us, double right_us) {
  std::lock_guard lock(mutex_);
  // The old command holds up to now: the new one starts here, not at the last sample.
  if (left_us != pwm_left_us_ || right_us != pwm_right_us_) AdvanceLocked(0);
  pwm_left_us_ = left_us;
  pwm_right_us_ = right_us;
}

void TwinWorld::Advance() {
  std::lock_guard lock(mutex_);
  AdvanceLocked(1000);
}

void TwinWorld::AdvanceLocked(std::int64_t min_step_us) {
  const std::int64_t now = clock_.MonotonicUs();
  if (now - last_us_ > 0 && now - last_us_ >= min_step_us) {
    // A stalled process must not integrate one huge step.
    const double dt = std::min(0.2, static_cast<double>(now - last_us_) * 1e-6);
    twin_.Step(pwm_left_us_, pwm_right_us_, dt);
    last_us_ = now;
  }
}

void TwinWorld::Sample(TwinSensors* sensors, TwinTruth* truth) {
  Advance();
  std::lock_guard lock(mutex_);
  if (sensors) *sensors = twin_.sensors();
  if (truth) *truth = twin_.truth();
}

void TwinWorld::SetOffline(SensorKind kind, bool off) {
  offline_[static_cast<int>(kind)].store(off);
}
bool TwinWorld::offline(SensorKind kind) const { return offline_[static_cast<int>(kind)].load(); }

bool TwinPwm::Write(double left_us, double right_us) {
  w_.SetPwm(left_us, right_us);
  return true;
}

bool TwinEncoders::Read(EncoderReading& out) {
  if (w_.offline(SensorKind::kEncoders)) return false;
  TwinSensors s;
  w_.Sample(&s, nullptr);
  const int cpr = w_.params().encoder_counts_per_rev;
  if (!have_previous_ || s.time_s > previous_time_s_) {
    if (have_previous_) {
      const double per_count = 2.0 * std::numbers::pi / cpr / (s.time_s - previous_time_s_);
      left_rad_s_ = static_cast<double>(s.encoder_left_counts - previous_left_) * per_count;
      right_rad_s_ = static_cast<double>(s.encoder_right_counts - previous_right_) * per_count;
    }
    previous_left_ = s.encoder_left_counts;
    previous_right_ = s.encoder_right_counts;
    previous_time_s_ = s.time_s;
    have_previous_ = true;
  }
  out.left_counts = s.encoder_left_counts;
  out.right_counts = s.encoder_right_counts;
  out.left_rad_s = left_rad_s_;
  out.right_rad_s = right_rad_s_;
  out.counts_per_rev = cpr;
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

}  // namespace ugv::firmware
