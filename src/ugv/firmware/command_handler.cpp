#include "ugv/firmware/command_handler.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "ugv/core/fixed_text.h"

namespace ugv::firmware {

namespace mav = ugv::mavlink;

namespace {

// A COMMAND_LONG parameter that must hold a whole number in [0, 2^24] (MAVLink
// sends mode numbers and flags as floats): false for a negative, fractional,
// huge or non-finite value, which a cast would turn into undefined behaviour.
bool WholeParam(float p, std::uint32_t* out) {
  if (!(p >= 0.0f && p <= 16777216.0f) || p != std::floor(p)) return false;
  *out = static_cast<std::uint32_t>(p);
  return true;
}

}  // namespace

void CommandHandler::Handle(const mav::FrameView& f, const mav::Message& m) {
  const std::uint8_t me = sysid_;
  if (f.sysid == me) return;  // our own frames echoed back
  const std::int64_t now = clock_.MonotonicUs();
  auto for_us = [me](std::uint8_t target) { return target == 0 || target == me; };
  if (std::holds_alternative<mav::Heartbeat>(m)) {
    data_.UpdateCommands([now](CommandData& c) { c.last_link_us = now; });
  } else if (const auto* cmd = std::get_if<mav::CommandLong>(&m)) {
    if (!for_us(cmd->target_system)) return;
    data_.UpdateCommands([now](CommandData& c) { c.last_link_us = now; });
    HandleCommand(f, *cmd);
  } else if (const auto* mc = std::get_if<mav::ManualControl>(&m)) {
    if (!for_us(mc->target)) return;
    data_.UpdateCommands([&](CommandData& c) {
      c.manual_forward = std::clamp(mc->x / 1000.0, -1.0, 1.0);
      c.manual_yaw = std::clamp(mc->r / 1000.0, -1.0, 1.0);
      c.manual_time_us = now;
      c.last_link_us = now;
    });
  } else if (const auto* act = std::get_if<mav::SetActuatorControlTarget>(&m)) {
    if (!for_us(act->target_system) || act->group_mlx != 0) return;
    HandleActuators(*act, now);
  }
}

void CommandHandler::HandleActuators(const mav::SetActuatorControlTarget& act, std::int64_t now) {
  const double l = static_cast<double>(act.controls[0]) * 20000.0;
  const double r = static_cast<double>(act.controls[1]) * 20000.0;
  if (!std::isfinite(l) || !std::isfinite(r)) return;  // a bad command is not a valid command
  const double left = std::clamp(std::round(l), -max_pwm_us_, max_pwm_us_);
  const double right = std::clamp(std::round(r), -max_pwm_us_, max_pwm_us_);
  // Stamped ahead of the uptime (and not too far): held for its time.
  const std::int64_t uptime = now - start_us_;
  const bool later =
      act.time_usec > static_cast<std::uint64_t>(std::max<std::int64_t>(0, uptime)) &&
      act.time_usec <= static_cast<std::uint64_t>(uptime + kMaxScheduleAheadUs);
  data_.UpdateCommands([&](CommandData& c) {
    c.last_link_us = now;
    if (later) {
      PromoteDueCommand(c, now);  // a pending one whose time has come is not lost
      c.pending_pwm_left_us = left;
      c.pending_pwm_right_us = right;
      c.pending_at_us = start_us_ + static_cast<std::int64_t>(act.time_usec);
    } else {
      c.auto_pwm_left_us = left;
      c.auto_pwm_right_us = right;
      c.auto_time_us = now;
      c.pending_at_us = 0;
    }
  });
}

void CommandHandler::HandleCommand(const mav::FrameView& f, const mav::CommandLong& c) {
  mav::CommandAck ack;
  ack.command = c.command;
  ack.target_system = f.sysid;
  ack.target_component = f.compid;
  FixedText<160> text;  // the refusal's STATUSTEXT, without heap
  switch (c.command) {
    case mav::kCmdComponentArmDisarm: {
      if (c.param[0] >= 0.5f) {
        const ArmResult r = target_.Arm();
        if (!r.ok) return Deny(ack, text.Format("arming refused: {}", r.reason));
        Reply(ack, mav::kResultAccepted);
        outbox_.Status(mav::kSeverityInfo, "armed");
      } else {
        target_.Disarm();
        Reply(ack, mav::kResultAccepted);
      }
      return;
    }
    case mav::kCmdDoSetMode:
      return HandleSetMode(c, ack);
    case mav::kCmdPreflightCalibration: {
      if (c.param[1] < 0.5f) {  // param2 = magnetometer; nothing else can be calibrated
        return Reply(ack, mav::kResultUnsupported);
      }
      Reason why;
      if (!target_.StartCalibration(&why)) {
        return Deny(ack, text.Format("calibration refused: {}", why.view()));
      }
      return Reply(ack, mav::kResultAccepted);
    }
    case mav::kCmdPreflightRebootShutdown: {
      std::uint32_t what = 0;
      if (!WholeParam(c.param[0], &what) || what != 1) return Reply(ack, mav::kResultUnsupported);
      if (target_.armed()) return Deny(ack, "reboot refused: disarm first");
      Reply(ack, mav::kResultAccepted);
      outbox_.Status(mav::kSeverityNotice, "rebooting");
      reboot_at_us_.store(clock_.MonotonicUs() + 200000);  // let the ACK go out first
      return;
    }
    default:
      return Reply(ack, mav::kResultUnsupported);
  }
}

void CommandHandler::HandleSetMode(const mav::CommandLong& c, mav::CommandAck& ack) {
  FixedText<160> text;  // the refusal's STATUSTEXT, without heap
  std::uint32_t base = 0, custom = 0;
  if (!WholeParam(c.param[0], &base) || !WholeParam(c.param[1], &custom)) {
    return Deny(ack, text.Format("mode change refused: base mode {} / custom mode {} are not "
                                 "whole numbers >= 0",
                                 c.param[0], c.param[1]));
  }
  FsmEvent e = FsmEvent::kSelectSafe;
  if (base & mav::kModeFlagCustomModeEnabled) {
    if (custom == static_cast<std::uint32_t>(FsmState::kRunAuto)) {
      e = FsmEvent::kSelectAuto;
    } else if (custom == static_cast<std::uint32_t>(FsmState::kRunManual)) {
      e = FsmEvent::kSelectManual;
    } else if (custom != static_cast<std::uint32_t>(FsmState::kSafe)) {
      return Deny(ack, text.Format("mode {} is not selectable (2 safe, 3 auto, 4 manual)", custom));
    }
  } else if (base & mav::kModeFlagAutoEnabled) {
    e = FsmEvent::kSelectAuto;
  } else if (base & mav::kModeFlagManualInputEnabled) {
    e = FsmEvent::kSelectManual;
  }
  Reason why;
  if (!target_.Request(e, &why)) {
    return Deny(ack, text.Format("mode change refused: {}", why.view()));
  }
  Reply(ack, mav::kResultAccepted);
}

void CommandHandler::Reply(mav::CommandAck& ack, std::uint8_t result) {
  ack.result = result;
  outbox_.Push(ack);
}

void CommandHandler::Deny(mav::CommandAck& ack, std::string_view why) {
  Reply(ack, mav::kResultDenied);
  outbox_.Status(mav::kSeverityWarning, why);
}

bool CommandHandler::RebootDue(std::int64_t now_us) {
  const std::int64_t reboot = reboot_at_us_.load();
  if (reboot <= 0 || now_us < reboot) return false;
  reboot_at_us_.store(0);
  return true;
}

}  // namespace ugv::firmware
