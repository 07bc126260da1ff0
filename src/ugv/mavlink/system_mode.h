#pragma once
// The firmware's state as the link carries it: HEARTBEAT custom_mode is the state
// of the firmware's state machine (docs/firmware.md, "State machine"; thesis §3.3.1).
// The firmware's FSM (firmware/fsm.h) uses this enumeration as its state type, so
// the firmware and its clients cannot disagree on the numbers.

#include <cstdint>
#include <string>
#include <string_view>

namespace ugv::mavlink {

enum class SystemMode : std::uint8_t {
  kInit = 0,
  kStartup = 1,
  kSafe = 2,
  kRunAuto = 3,
  kRunManual = 4,
  kCalibrating = 5,
  kFailsafeLink = 6,
  kFailsafeSensor = 7,
  kFailsafeStorage = 8,
};
inline constexpr std::uint8_t kSystemModeCount = 9;

/// "SYS_SAFE", ...; "?" for a number outside the enumeration.
constexpr std::string_view SystemModeName(SystemMode m) {
  switch (m) {
    case SystemMode::kInit:
      return "SYS_INIT";
    case SystemMode::kStartup:
      return "SYS_STARTUP";
    case SystemMode::kSafe:
      return "SYS_SAFE";
    case SystemMode::kRunAuto:
      return "SYS_RUN_AUTO";
    case SystemMode::kRunManual:
      return "SYS_RUN_MANUAL";
    case SystemMode::kCalibrating:
      return "SYS_CALIBRATING";
    case SystemMode::kFailsafeLink:
      return "SYS_FAILSAFE_LINK";
    case SystemMode::kFailsafeSensor:
      return "SYS_FAILSAFE_SENSOR";
    case SystemMode::kFailsafeStorage:
      return "SYS_FAILSAFE_STORAGE";
  }
  return "?";
}

/// The name of a HEARTBEAT custom_mode: "SYS_SAFE", ..., or "mode N" when unknown.
inline std::string CustomModeName(std::uint32_t custom_mode) {
  if (custom_mode >= kSystemModeCount) return "mode " + std::to_string(custom_mode);
  return std::string(SystemModeName(static_cast<SystemMode>(custom_mode)));
}

constexpr std::uint32_t ToCustomMode(SystemMode m) { return static_cast<std::uint32_t>(m); }

/// The failure states: entering one stops the motors and disarms.
constexpr bool IsFailureMode(SystemMode m) {
  return m == SystemMode::kFailsafeLink || m == SystemMode::kFailsafeSensor ||
         m == SystemMode::kFailsafeStorage;
}
constexpr bool IsFailureCustomMode(std::uint32_t custom_mode) {
  return custom_mode < kSystemModeCount && IsFailureMode(static_cast<SystemMode>(custom_mode));
}

}  // namespace ugv::mavlink
