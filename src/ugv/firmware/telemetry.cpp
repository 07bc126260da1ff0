#include "ugv/firmware/telemetry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ugv::firmware {

namespace mav = ugv::mavlink;

void Telemetry::Tick(std::int64_t now_us, const TelemetrySnapshot& snap, MessageSink& out) {
  const std::int64_t period_us = static_cast<std::int64_t>(1e6 / rate_hz_);
  const int tick = tick_++;
  const int per_second = std::max(1, static_cast<int>(std::lround(rate_hz_)));
  if (tick % per_second == 0) SendHeartbeat(snap, out);
  // No sensor sample yet: nothing true to report.
  if (snap.sensors.seq != 0) {
    SendSample(snap.sensors, out);
    if (tick % std::max(1, per_second / 10) == 0) {
      const auto t_us = static_cast<std::uint64_t>(std::max<std::int64_t>(0, snap.uptime_us));
      mav::ServoOutputRaw so;
      so.time_usec = static_cast<std::uint32_t>(t_us & 0xFFFFFFFFu);
      // Offset binary: the signed PWM (-20000..20000 µs) fits the unsigned field exactly.
      so.servo_raw[0] =
          static_cast<std::uint16_t>(std::lround(snap.actuation.pwm_left_us + 20000.0));
      so.servo_raw[1] =
          static_cast<std::uint16_t>(std::lround(snap.actuation.pwm_right_us + 20000.0));
      out.Send(so);
    }
  }
  next_us_ += period_us;
  if (now_us - next_us_ > 10 * period_us) next_us_ = now_us + period_us;
}

void Telemetry::SendHeartbeat(const TelemetrySnapshot& snap, MessageSink& out) const {
  const SystemFlags& fl = snap.flags;
  const FsmState st = snap.state;
  mav::Heartbeat hb;
  hb.custom_mode = static_cast<std::uint32_t>(st);
  hb.base_mode = mav::kModeFlagCustomModeEnabled | (fl.armed ? mav::kModeFlagSafetyArmed : 0) |
                 (st == FsmState::kRunAuto ? mav::kModeFlagAutoEnabled : 0) |
                 (st == FsmState::kRunManual ? mav::kModeFlagManualInputEnabled : 0);
  hb.system_status = IsFailure(st)                  ? mav::kMavStateCritical
                     : IsRunning(st)                ? mav::kMavStateActive
                     : st == FsmState::kCalibrating ? mav::kMavStateCalibrating
                     : st == FsmState::kSafe        ? mav::kMavStateStandby
                                                    : mav::kMavStateBoot;
  out.Send(hb);
  mav::SysStatus ss;
  const std::uint32_t present = mav::kSensor3dGyro | mav::kSensor3dAccel | mav::kSensor3dMag |
                                mav::kSensorMotorOutputs | mav::kSensorPropulsion |
                                mav::kSensorLogging | mav::kSensorPrearmCheck;
  auto bit = [](bool on, std::uint32_t b) { return on ? b : std::uint32_t{0}; };
  ss.sensors_present = present;
  ss.sensors_enabled = present;
  ss.sensors_health = bit(fl.imu_online, mav::kSensor3dGyro | mav::kSensor3dAccel) |
                      bit(fl.magnetometer_online && fl.magnetometer_calibrated, mav::kSensor3dMag) |
                      bit(fl.pwm_active, mav::kSensorMotorOutputs) |
                      bit(fl.encoders_online, mav::kSensorPropulsion) |
                      bit(fl.logger_running, mav::kSensorLogging) |
                      bit(Commander::CheckArming(fl, st).ok, mav::kSensorPrearmCheck);
  ss.errors_comm =
      static_cast<std::uint16_t>(std::min<std::uint64_t>(snap.parser.bad_checksum, 65535));
  out.Send(ss);
}

void Telemetry::SendSample(const SensorData& s, MessageSink& out) const {
  // The samples carry the time the sensing task took them.
  const auto sample_us = static_cast<std::uint64_t>(std::max<std::int64_t>(0, s.time_us));
  mav::HighresImu imu;
  imu.time_usec = sample_us;
  for (std::size_t i = 0; i < 3; ++i) {
    imu.acc_m_s2[i] = static_cast<float>(s.imu.accel_m_s2[i]);
    imu.gyro_rad_s[i] = static_cast<float>(s.imu.gyro_rad_s[i]);
    imu.mag_gauss[i] = static_cast<float>(s.mag.field_ut[i] * 0.01);
  }
  imu.fields_updated = 0x1FF;  // acc, gyro, mag (bits 0-8)
  out.Send(imu);
  mav::WheelDistance wd;
  wd.time_usec = sample_us;
  wd.count = 2;
  const double cpr = s.encoders.counts_per_rev > 0 ? s.encoders.counts_per_rev : 1.0;
  wd.distance_m[0] =
      static_cast<double>(s.encoders.left_counts) * 2 * std::numbers::pi / cpr * wheel_radius_m_;
  wd.distance_m[1] =
      static_cast<double>(s.encoders.right_counts) * 2 * std::numbers::pi / cpr * wheel_radius_m_;
  out.Send(wd);
  mav::UgvMagHeading mh;
  mh.time_usec = sample_us;
  mh.calibrated = s.mag_calibrated ? 1 : 0;
  mh.heading_rad = static_cast<float>(s.mag_heading_rad);
  mh.mag_x_ut = static_cast<float>(s.mag_cal_x_ut);
  mh.mag_y_ut = static_cast<float>(s.mag_cal_y_ut);
  out.Send(mh);
  if (s.truth_valid) {
    mav::UgvTruth t;
    t.time_usec = sample_us;
    t.x_m = static_cast<float>(s.truth.x_m);
    t.y_m = static_cast<float>(s.truth.y_m);
    t.psi_rad = static_cast<float>(s.truth.psi_rad);
    t.v_m_s = static_cast<float>(s.truth.v_m_s);
    t.omega_rad_s = static_cast<float>(s.truth.omega_rad_s);
    t.omega_left_rad_s = static_cast<float>(s.truth.omega_left_rad_s);
    t.omega_right_rad_s = static_cast<float>(s.truth.omega_right_rad_s);
    out.Send(t);
  }
}

}  // namespace ugv::firmware
