#pragma once
// `ugv record --firmware`: the recording protocol (sim/recording.h, the same plan
// as on the twin) run through a firmware over MAVLink with the firmware client
// (docs/data.md, "Recording through the firmware"): arm, SYS_RUN_AUTO, each
// experiment from rest with its PWM commands at Ts slots of the firmware's own
// clock (the WHEEL_DISTANCE stamps; each command sent one slot ahead, stamped for
// its slot's start, so the host's latency does not move it), the wheel speeds over
// each slot, a stop between experiments, safe and disarmed at the end.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "ugv/mavlink/link.h"
#include "ugv/sim/recording.h"
#include "ugv/sysid/data/firmware_logs.h"
#include "ugv/teleop/pad_link.h"

namespace ugv::cli {

/// The protocol of --samples and --experiments "CE,CV,JE,JV" (empty: the default
/// counts), as `ugv record` and `ugv demo --deployed` take them; throws InputError
/// naming --experiments for anything but four counts >= 0, not all 0.
RecordingProtocol ProtocolFromFlags(int samples, const std::string& experiments);

/// The PWM (left, right) of slot k of an experiment, sent one slot ahead; nullopt
/// stops the recording (`why` says why).
using SlotCommand =
    std::function<std::optional<std::pair<double, double>>(std::size_t k, std::string* why)>;

/// The pad's stick as PWM slots (the firmware's manual mix, ::ugv::teleop::StickToPwm, so
/// the pad drives as in `ugv teleop --gamepad`): each experiment holds PWM 0 until
/// the stick has been centred; the pad going away or its stop button stops the
/// recording. Only the stop button counts (the recording arms and disarms itself).
SlotCommand GamepadSlots(::ugv::teleop::PadLink& pad);

/// The protocol with each joystick experiment replaced by a human-driven one of
/// the same length and role (`ugv record --firmware --gamepad`): named gamepad_NN,
/// kind "gamepad", its commands taken from the pad while it is recorded.
std::vector<PlannedExperiment> WithGamepadExperiments(std::vector<PlannedExperiment> plan);

struct FirmwareRecordingOptions {
  std::string udp_local = "127.0.0.1:14550";
  std::string udp_remote = "127.0.0.1:14556";
  mavlink::LinkConfig link;       ///< this end (a ground station) and its signing key
  double wheel_radius_m = 0.025;  ///< the firmware's WHEEL_DISTANCE radius
  double connect_timeout_s = 10.0;
  double rest_speed_rad_s =
      0.05;                  ///< "at rest" between experiments: both sprockets slower than this
  double rest_hold_s = 1.0;  ///< ... for this long
  double rest_timeout_s = 20.0;
  double telemetry_timeout_s = 1.0;  ///< no telemetry this long = link lost: the recording stops
  /// A slot is late when its WHEEL_DISTANCE sample is stamped more than this after the
  /// slot's start, or when its command could only go out after the slot began (the
  /// host fell behind the firmware's clock: the row's wheel speed and the command's
  /// start are off by as much).
  double late_slot_s = 0.03;
  /// An experiment with more than this fraction of late slots is recorded again ...
  double max_late_fraction = 0.01;
  int max_attempts = 3;  ///< ... up to this many times in all (then kept, and reported)
  const std::atomic<bool>* stop = nullptr;
  /// The commands of the experiments of kind "gamepad" (required when any is planned).
  SlotCommand gamepad;
};

struct FirmwareRecording {
  std::vector<FirmwareExperiment> experiments;  ///< the complete ones, in order
  bool complete = false;                        ///< every planned experiment was recorded
  std::string stopped_by;  ///< why not ("interrupted", "link lost at ...", the firmware's failsafe)
  /// Worst delay from the arrival of a slot's WHEEL_DISTANCE to its command going out.
  double max_command_lag_s = 0.0;
  int late_slots = 0;  ///< in the experiments kept
  double max_slot_delay_s =
      0.0;           ///< worst stamp of a slot's sample after the slot's start (kept experiments)
  int repeated = 0;  ///< experiments recorded again because too many slots were late
};

/// Runs `plan` through the firmware. Throws std::runtime_error when the firmware
/// cannot be started (no link, refused arming, ...); a recording stopped midway
/// returns what it completed (the firmware is left safe and disarmed).
FirmwareRecording RecordThroughFirmware(const std::vector<PlannedExperiment>& plan,
                                        double sample_time_s,
                                        const FirmwareRecordingOptions& options);

}  // namespace ugv::cli
