#include "ugv/firmware/commander.h"

namespace ugv::firmware {

ArmResult Commander::CheckArming(const SystemFlags& f, FsmState state) {
  if (f.storage_failed) return {false, kArmRefusalStorage};
  if (!f.encoders_online) return {false, "encoders offline"};
  if (!f.imu_online) return {false, "IMU offline"};
  if (!f.magnetometer_online) return {false, "magnetometer offline"};
  if (!f.magnetometer_calibrated) return {false, kArmRefusalUncalibrated};
  if (!f.pwm_active) return {false, "PWM interface not active"};
  if (IsFailure(state)) return {false, "in a failure state: recover to SYS_SAFE first"};
  if (state != FsmState::kSafe && !IsRunning(state)) return {false, "state does not allow arming"};
  return {true, "armed"};
}

ArmResult Commander::TryArm(FsmState state) {
  std::unique_lock lock(mutex_);
  const ArmResult r = CheckArming(flags_, state);
  if (r.ok) flags_.armed = true;
  return r;
}

void Commander::Disarm() {
  std::unique_lock lock(mutex_);
  flags_.armed = false;
}

}  // namespace ugv::firmware
