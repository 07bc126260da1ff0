#include "ugv/firmware/sensing.h"

#include <cmath>

namespace ugv::firmware {

void ReadSensors(const Hal& hal, std::int64_t time_us, SensorData& s) {
  s.time_us = time_us;
  ++s.seq;
  s.encoders_ok = hal.encoders->Read(s.encoders) && std::isfinite(s.encoders.left_rad_s) &&
                  std::isfinite(s.encoders.right_rad_s);
  s.imu_ok = hal.imu->Read(s.imu);
  for (int i = 0; i < 3; ++i) {
    s.imu_ok = s.imu_ok && std::isfinite(s.imu.gyro_rad_s[i]) && std::isfinite(s.imu.accel_m_s2[i]);
  }
  s.mag_ok = hal.magnetometer->Read(s.mag);
  for (int i = 0; i < 3; ++i) s.mag_ok = s.mag_ok && std::isfinite(s.mag.field_ut[i]);
  s.truth_valid = hal.truth != nullptr && hal.truth->Read(s.truth);
}

bool SensorHealth::Observe(const SensorData& s, std::int64_t now_us, Commander& commander) {
  if (s.encoders_ok != reported_.encoders_online || s.imu_ok != reported_.imu_online ||
      s.mag_ok != reported_.magnetometer_online) {
    commander.Update([&](SystemFlags& f) {
      f.encoders_online = s.encoders_ok;
      f.imu_online = s.imu_ok;
      f.magnetometer_online = s.mag_ok;
    });
    reported_.encoders_online = s.encoders_ok;
    reported_.imu_online = s.imu_ok;
    reported_.magnetometer_online = s.mag_ok;
  }
  const bool all_ok = s.encoders_ok && s.imu_ok && s.mag_ok;
  if (!all_ok) {
    online_since_us_ = 0;
  } else if (online_since_us_ == 0) {
    online_since_us_ = now_us;
  }
  return all_ok;
}

const char* SensorHealth::FailureText(const SensorData& s) {
  return !s.encoders_ok ? "FAILSAFE: encoders offline, motors stopped, disarmed"
         : !s.imu_ok    ? "FAILSAFE: IMU offline, motors stopped, disarmed"
                        : "FAILSAFE: magnetometer offline, motors stopped, disarmed";
}

}  // namespace ugv::firmware
