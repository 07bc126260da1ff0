#pragma once
// Finite state machine of the firmware (docs/firmware.md, thesis §3.3.1, fig. 3.3),
// with the two failure states the thesis left unimplemented:
//
//   SYS_INIT --init_done--> SYS_STARTUP --startup_done--> SYS_SAFE
//   SYS_SAFE <--select--> SYS_RUN_AUTO <--select--> SYS_RUN_MANUAL (and back to SAFE)
//   SYS_SAFE --calibration_start--> SYS_CALIBRATING --calibration_done--> SYS_SAFE
//   SYS_RUN_AUTO | SYS_RUN_MANUAL --link_lost (armed only)--> SYS_FAILSAFE_LINK
//   SYS_FAILSAFE_LINK --link_restored--> SYS_SAFE
//   SAFE | RUN_* | CALIBRATING | FAILSAFE_LINK --sensor_failed--> SYS_FAILSAFE_SENSOR
//   SYS_FAILSAFE_SENSOR --sensors_recovered--> SYS_SAFE
//   SYS_STARTUP --storage_failed--> SYS_FAILSAFE_STORAGE (no way out but a restart)
//
// Entering a failure state stops the motors and disarms (firmware.cpp);
// recovery always lands in SYS_SAFE, disarmed, so driving again needs an
// explicit arm and mode selection. SYS_FAILSAFE_STORAGE (the storage could not
// be mounted at start) is left only by a restart, which mounts it again. The
// transition function is pure; StateMachine holds the firmware's current state.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string_view>

#include "ugv/firmware/sync.h"
#include "ugv/mavlink/system_mode.h"

namespace ugv::firmware {

/// The state numbers are the link's (HEARTBEAT custom_mode): one enumeration for the
/// firmware and its clients.
using FsmState = mavlink::SystemMode;

enum class FsmEvent : std::uint8_t {
  kInitDone,
  kStartupDone,
  kSelectSafe,
  kSelectAuto,
  kSelectManual,
  kCalibrationStart,
  kCalibrationDone,
  kLinkLost,
  kLinkRestored,
  kSensorFailed,
  kSensorsRecovered,
  kStorageFailed,
};

std::string_view ToString(FsmState s);  ///< "SYS_SAFE", ...
std::string_view ToString(FsmEvent e);

/// The next state, or nullopt when `event` is not allowed in `state`.
std::optional<FsmState> NextState(FsmState state, FsmEvent event);

/// States in which the motors may be driven by commands.
constexpr bool IsRunning(FsmState s) {
  return s == FsmState::kRunAuto || s == FsmState::kRunManual;
}
constexpr bool IsFailure(FsmState s) { return mavlink::IsFailureMode(s); }

/// The firmware's current state, shared by its tasks: any task reads it, and a
/// transition is checked and applied under a lock, so two tasks cannot both leave
/// the same state (a failsafe and a mode request racing).
class StateMachine {
 public:
  FsmState state() const { return state_.load(); }
  /// Applies `event` when NextState allows it in the current state; false
  /// (the state unchanged) when not.
  bool Transition(FsmEvent event) {
    std::lock_guard lock(mutex_);
    const std::optional<FsmState> next = NextState(state_.load(), event);
    if (!next) return false;
    state_.store(*next);
    return true;
  }
  /// Back to SYS_INIT (a start).
  void Reset() { state_.store(FsmState::kInit); }

 private:
  std::atomic<FsmState> state_{FsmState::kInit};
  Mutex mutex_;
};

}  // namespace ugv::firmware
