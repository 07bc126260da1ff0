#pragma once
// The digital twin as the firmware's motors and sensors (simulation in the
// loop): the host's ugv-firmware (host/twin_hal.h) and the emulated
// microcontroller image (mcu/mps2/, simulation in hardware) use the same parts.
//
// The twin advances in real time: every sensor read first integrates the twin
// from the previous integration to now with the PWM last written (reads within
// 1 ms share one sample), so sensing, actuation and the twin stay consistent
// without a task of their own; Advance() lets a scheduler integrate it outside
// the firmware's steps. A new PWM first integrates up to now with the old one,
// so each command holds from the moment it is written (zero-order hold).

#include <atomic>
#include <cstdint>

#include "ugv/firmware/hal.h"
#include "ugv/firmware/sync.h"
#include "ugv/model/twin.h"

namespace ugv::firmware {

enum class SensorKind { kEncoders, kImu, kMagnetometer };

/// The simulated robot shared by the HAL parts below.
class TwinWorld {
 public:
  TwinWorld(TwinParams params, std::uint64_t seed, Clock& clock);
  void SetPwm(double left_us, double right_us);
  /// Integrates the twin up to now (at most 0.2 s at once; nothing when less
  /// than 1 ms passed since the last integration).
  void Advance();
  /// Advance, then a copy of the twin's sensors and truth.
  void Sample(TwinSensors* sensors, TwinTruth* truth);
  /// Fault injection for tests: an offline sensor's reads fail.
  void SetOffline(SensorKind kind, bool offline);
  bool offline(SensorKind kind) const;
  const TwinParams& params() const { return twin_.params(); }

 private:
  Clock& clock_;
  mutable Mutex mutex_;
  DevastatorTwin twin_;
  double pwm_left_us_ = 0.0, pwm_right_us_ = 0.0;
  std::int64_t last_us_ = 0;
  void AdvanceLocked(std::int64_t min_step_us);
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
  /// Counts, and the speed as their difference since the previous read over
  /// the time between the reads (as an encoder driver measures it).
  bool Read(EncoderReading& out) override;

 private:
  TwinWorld& w_;
  bool have_previous_ = false;
  std::int64_t previous_left_ = 0, previous_right_ = 0;
  double previous_time_s_ = 0.0, left_rad_s_ = 0.0, right_rad_s_ = 0.0;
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

}  // namespace ugv::firmware
