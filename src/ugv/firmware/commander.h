#pragma once
// Commander (thesis §3.3.2): the system flags behind a read-write lock, and
// the arming checks. Many threads read the flags every cycle; writes are rare
// (a sensor changing status, an arm request), so readers share the lock.

#include <mutex>
#include <shared_mutex>
#include <string_view>

#include "ugv/core/fixed_text.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/sync.h"

namespace ugv::firmware {

struct SystemFlags {
  bool storage_mounted = false;
  bool storage_failed = false;  ///< the storage was required but could not be mounted at start
  bool encoders_online = false;
  bool imu_online = false;
  bool magnetometer_online = false;
  bool magnetometer_calibrated = false;
  bool pwm_active = false;
  bool logger_running = false;
  bool armed = false;
};

/// The reason of an arming refusal for a storage that failed at start.
inline constexpr std::string_view kArmRefusalStorage = "storage not mounted";

/// The reason of an arming refusal for a magnetometer without a calibration.
inline constexpr std::string_view kArmRefusalUncalibrated = "magnetometer not calibrated";

/// Why a request was refused: a fixed buffer, so refusals allocate nothing.
using Reason = FixedText<128>;

struct ArmResult {
  bool ok = false;
  std::string_view reason;  ///< why arming was refused (static text)
};

class Commander {
 public:
  SystemFlags flags() const {
    std::shared_lock lock(mutex_);
    return flags_;
  }
  bool armed() const {
    std::shared_lock lock(mutex_);
    return flags_.armed;
  }
  /// Applies `f(SystemFlags&)` under the write lock.
  template <class F>
  void Update(F&& f) {
    std::unique_lock lock(mutex_);
    f(flags_);
  }
  /// Arms when every check passes in `state`; otherwise reports the first failure.
  ArmResult TryArm(FsmState state);
  void Disarm();

  /// The arming checks alone (no state change).
  static ArmResult CheckArming(const SystemFlags& f, FsmState state);

 private:
  mutable SharedMutex mutex_;
  SystemFlags flags_;
};

}  // namespace ugv::firmware
