#pragma once
// The firmware's MAVLink command handling (docs/firmware.md, "MAVLink"): each
// valid message from the companion becomes commands in GlobalData, a request to
// the firmware (arm, mode, calibration, reboot) and its COMMAND_ACK, with a
// STATUSTEXT saying why on a refusal. The net_rx task's only.
//
//   HEARTBEAT                     the link is alive (link-loss failsafe)
//   COMMAND_LONG                  ARM_DISARM, DO_SET_MODE, PREFLIGHT_CALIBRATION
//                                 (magnetometer), PREFLIGHT_REBOOT_SHUTDOWN (reboot);
//                                 any other: UNSUPPORTED
//   MANUAL_CONTROL                the stick of SYS_RUN_MANUAL
//   SET_ACTUATOR_CONTROL_TARGET   the PWM of SYS_RUN_AUTO, now or scheduled (below)
// Messages addressed to another system are ignored, as are our own frames echoed
// back. Each one for us is link activity (the link-loss failsafe), except a
// SET_ACTUATOR_CONTROL_TARGET of another control group or with non-finite controls,
// which is ignored: a bad command is not a valid command.
//
// Scheduled commands: a SET_ACTUATOR_CONTROL_TARGET whose time_usec lies ahead of
// the firmware's uptime by at most kMaxScheduleAheadUs is held (one pending command:
// a newer one replaces it, an immediate one cancels it) and applied at the actuation
// tick nearest that time; any other stamp (0, past, Unix time, far ahead) applies at
// the next tick.

#include <atomic>
#include <cstdint>
#include <string_view>

#include "ugv/firmware/commander.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/outbox.h"
#include "ugv/mavlink/frame.h"
#include "ugv/mavlink/messages.h"

namespace ugv::firmware {

/// The furthest ahead a scheduled command may be stamped (µs of uptime).
inline constexpr std::int64_t kMaxScheduleAheadUs = 500'000;

/// What the command handler asks of the firmware (Firmware; a test's fake).
class CommandTarget {
 public:
  virtual ~CommandTarget() = default;
  virtual ArmResult Arm() = 0;
  virtual void Disarm() = 0;
  virtual bool armed() const = 0;
  /// An FSM transition; false with the reason when not allowed.
  virtual bool Request(FsmEvent event, Reason* reason) = 0;
  /// Starts the magnetometer calibration; false with the reason.
  virtual bool StartCalibration(Reason* reason) = 0;
};

class CommandHandler {
 public:
  /// Commands for system `sysid` (0 addresses every system); a commanded PWM is
  /// clamped to max_pwm_us. All references outlive the handler.
  CommandHandler(Clock& clock, GlobalData& data, Outbox& outbox, CommandTarget& target,
                 std::uint8_t sysid, double max_pwm_us)
      : clock_(clock),
        data_(data),
        outbox_(outbox),
        target_(target),
        sysid_(sysid),
        max_pwm_us_(max_pwm_us) {}

  /// The firmware started at start_us (monotonic): the origin of the uptime that
  /// scheduled commands are stamped with.
  void Restart(std::int64_t start_us) { start_us_ = start_us; }
  /// One valid message from the companion (the link checked checksum and signing).
  void Handle(const mavlink::FrameView& frame, const mavlink::Message& m);
  /// Whether a reboot was commanded and its time (after the ACK went out) has come
  /// at now_us; true once per command.
  bool RebootDue(std::int64_t now_us);

 private:
  void HandleCommand(const mavlink::FrameView& frame, const mavlink::CommandLong& c);
  void HandleSetMode(const mavlink::CommandLong& c, mavlink::CommandAck& ack);
  void HandleActuators(const mavlink::SetActuatorControlTarget& act, std::int64_t now);
  /// Queues `ack` with `result`.
  void Reply(mavlink::CommandAck& ack, std::uint8_t result);
  /// Queues `ack` DENIED and a STATUSTEXT (warning) saying why.
  void Deny(mavlink::CommandAck& ack, std::string_view why);

  Clock& clock_;
  GlobalData& data_;
  Outbox& outbox_;
  CommandTarget& target_;
  const std::uint8_t sysid_;
  const double max_pwm_us_;
  std::int64_t start_us_ = 0;
  std::atomic<std::int64_t> reboot_at_us_{0};  ///< monotonic; 0 = none (read by supervision)
};

}  // namespace ugv::firmware
