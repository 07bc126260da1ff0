#pragma once
// The sensing task's parts (docs/firmware.md, "Failsafes"): reading the sensors
// into a sample, and the sensors' health the sensor failsafe acts on. The task
// itself (Firmware::SensingStep) adds the calibrated heading, shares the sample
// and enters the failsafe.

#include <cstdint>

#include "ugv/firmware/commander.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"

namespace ugv::firmware {

/// Reads encoders, IMU, magnetometer and (when present) the truth into `s`, taken
/// at time_us, and counts it (seq). A sensor is ok when it read and every value is
/// finite: a NaN is a failed sensor, not a value to drive by. The calibrated fields
/// are left to the calibration (MagCalibrator::Correct). Allocates nothing.
void ReadSensors(const Hal& hal, std::int64_t time_us, SensorData& s);

/// Which sensors the commander reports online, and since when all have been: the
/// sensing task's state between periods (the supervision reads the time).
class SensorHealth {
 public:
  /// The online flags the commander holds after the start-up probe: the first
  /// sample then updates only what differs.
  void StartFrom(const SystemFlags& probed) { reported_ = probed; }
  /// One sample at now_us: updates the commander's online flags when a sensor's
  /// status changed (only then: its writes are rare, commander.h) and restarts the
  /// online time when one is offline. Returns whether all sensors are online.
  bool Observe(const SensorData& s, std::int64_t now_us, Commander& commander);
  /// Whether all sensors have been online for more than duration_us at now_us.
  bool OnlineLongerThan(std::int64_t now_us, std::int64_t duration_us) const {
    return online_since_us_ > 0 && now_us - online_since_us_ > duration_us;
  }
  /// The failsafe's STATUSTEXT for a sample with a sensor offline: it names the first
  /// of encoders, IMU, magnetometer that is.
  static const char* FailureText(const SensorData& s);

 private:
  SystemFlags reported_;              ///< the online flags last given to the commander
  std::int64_t online_since_us_ = 0;  ///< first sample of the all-online run; 0 = not online
};

}  // namespace ugv::firmware
