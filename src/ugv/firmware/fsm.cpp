#include "ugv/firmware/fsm.h"

namespace ugv::firmware {

std::string_view ToString(FsmState s) { return mavlink::SystemModeName(s); }

std::string_view ToString(FsmEvent e) {
  switch (e) {
    case FsmEvent::kInitDone:
      return "init_done";
    case FsmEvent::kStartupDone:
      return "startup_done";
    case FsmEvent::kSelectSafe:
      return "select_safe";
    case FsmEvent::kSelectAuto:
      return "select_auto";
    case FsmEvent::kSelectManual:
      return "select_manual";
    case FsmEvent::kCalibrationStart:
      return "calibration_start";
    case FsmEvent::kCalibrationDone:
      return "calibration_done";
    case FsmEvent::kLinkLost:
      return "link_lost";
    case FsmEvent::kLinkRestored:
      return "link_restored";
    case FsmEvent::kSensorFailed:
      return "sensor_failed";
    case FsmEvent::kSensorsRecovered:
      return "sensors_recovered";
    case FsmEvent::kStorageFailed:
      return "storage_failed";
  }
  return "?";
}

std::optional<FsmState> NextState(FsmState s, FsmEvent e) {
  using S = FsmState;
  using E = FsmEvent;
  const bool operative = s == S::kSafe || IsRunning(s);
  switch (e) {
    case E::kInitDone:
      if (s == S::kInit) return S::kStartup;
      break;
    case E::kStartupDone:
      if (s == S::kStartup) return S::kSafe;
      break;
    case E::kSelectSafe:
      if (operative) return S::kSafe;
      break;
    case E::kSelectAuto:
      if (operative) return S::kRunAuto;
      break;
    case E::kSelectManual:
      if (operative) return S::kRunManual;
      break;
    case E::kCalibrationStart:
      if (s == S::kSafe) return S::kCalibrating;
      break;
    case E::kCalibrationDone:
      if (s == S::kCalibrating) return S::kSafe;
      break;
    case E::kLinkLost:
      if (IsRunning(s)) return S::kFailsafeLink;
      break;
    case E::kLinkRestored:
      if (s == S::kFailsafeLink) return S::kSafe;
      break;
    case E::kSensorFailed:
      if (operative || s == S::kCalibrating || s == S::kFailsafeLink) return S::kFailsafeSensor;
      break;
    case E::kSensorsRecovered:
      if (s == S::kFailsafeSensor) return S::kSafe;
      break;
    case E::kStorageFailed:
      if (s == S::kStartup) return S::kFailsafeStorage;
      break;
  }
  return std::nullopt;
}

}  // namespace ugv::firmware
