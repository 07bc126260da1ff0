#pragma once
// GlobalData (thesis §3.3.5): the sensor and actuation data shared between
// the firmware threads, behind one mutex. Copies in and out are small PODs,
// so the critical sections are short and never allocate.

#include <cmath>
#include <cstdint>
#include <mutex>

#include "ugv/firmware/fsm.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/sync.h"

namespace ugv::firmware {

struct SensorData {
  std::int64_t time_us = 0;  ///< when the sample was taken: the firmware's uptime
  std::uint64_t seq = 0;
  EncoderReading encoders;
  ImuReading imu;
  MagReading mag;
  bool encoders_ok = false, imu_ok = false, mag_ok = false;
  bool mag_calibrated = false;
  double mag_cal_x_ut = 0.0, mag_cal_y_ut = 0.0;  ///< calibrated horizontal field
  double mag_heading_rad = NAN;                   ///< NaN while uncalibrated
  bool truth_valid = false;
  TruthReading truth;
};

struct ActuationData {
  std::int64_t time_us = 0;
  double pwm_left_us = 0.0, pwm_right_us = 0.0;  ///< what was written to the H-bridge
  FsmState state = FsmState::kInit;
  bool armed = false;
};

/// The latest commands from the companion.
struct CommandData {
  double auto_pwm_left_us = 0.0, auto_pwm_right_us = 0.0;
  std::int64_t auto_time_us = 0;
  /// A SET_ACTUATOR_CONTROL_TARGET stamped for later (firmware.h, "Scheduled
  /// commands"): applied at the actuation tick nearest `pending_at_us`
  /// (monotonic time); 0 = none.
  double pending_pwm_left_us = 0.0, pending_pwm_right_us = 0.0;
  std::int64_t pending_at_us = 0;
  double manual_forward = 0.0, manual_yaw = 0.0;  ///< -1..1 (MANUAL_CONTROL x, r / 1000)
  std::int64_t manual_time_us = 0;
  std::int64_t last_link_us = 0;  ///< last valid HEARTBEAT or command; 0 = never
};

/// A pending scheduled command due by `now_us` (monotonic) becomes the auto command.
inline void PromoteDueCommand(CommandData& c, std::int64_t now_us) {
  if (c.pending_at_us == 0 || now_us < c.pending_at_us) return;
  c.auto_pwm_left_us = c.pending_pwm_left_us;
  c.auto_pwm_right_us = c.pending_pwm_right_us;
  c.auto_time_us = now_us;
  c.pending_at_us = 0;
}

class GlobalData {
 public:
  SensorData sensors() const {
    std::lock_guard lock(mutex_);
    return sensors_;
  }
  void set_sensors(const SensorData& s) {
    std::lock_guard lock(mutex_);
    sensors_ = s;
  }
  ActuationData actuation() const {
    std::lock_guard lock(mutex_);
    return actuation_;
  }
  void set_actuation(const ActuationData& a) {
    std::lock_guard lock(mutex_);
    actuation_ = a;
  }
  CommandData commands() const {
    std::lock_guard lock(mutex_);
    return commands_;
  }
  template <class F>
  void UpdateCommands(F&& f) {
    std::lock_guard lock(mutex_);
    f(commands_);
  }

 private:
  mutable Mutex mutex_;
  SensorData sensors_;
  ActuationData actuation_;
  CommandData commands_;
};

}  // namespace ugv::firmware
