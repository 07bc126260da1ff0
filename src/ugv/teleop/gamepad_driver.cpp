#include "ugv/teleop/gamepad_driver.h"

#include <stdexcept>

namespace ugv::teleop {

const char* ToString(DriveState s) {
  switch (s) {
    case DriveState::kNoPad:
      return "no pad";
    case DriveState::kDisarmed:
      return "disarmed";
    case DriveState::kManual:
      return "manual";
    case DriveState::kAuto:
      return "auto";
    case DriveState::kQuit:
      return "quit";
  }
  return "?";
}

void GamepadDriver::Send(Stick s) {
  if (s == sent_) return;
  target_.SetStick(s);
  sent_ = s;
}

void GamepadDriver::Stop(DriveState next) {
  if (engaged()) {
    target_.SetStick({});  // at once, before the stop sequence's acknowledged commands
    sent_ = {};
    stop_ok_ = target_.Disengage() && stop_ok_;
  }
  latched_ = false;
  state_ = next;
}

void GamepadDriver::Press(PadButton b) {
  ++presses_;
  switch (b) {
    case PadButton::kStop:
      Stop(DriveState::kQuit);
      break;
    case PadButton::kDisarm:
      if (engaged()) {
        Stop(DriveState::kDisarmed);
        note_("disarmed (press arm to drive again)");
      }
      break;
    case PadButton::kArm:
      if (state_ != DriveState::kDisarmed) break;
      try {
        target_.Engage();
      } catch (const std::runtime_error& e) {
        note_(std::string("arming failed: ") + e.what());
        break;
      }
      ++engagements_;
      state_ = DriveState::kManual;
      latched_ = true;
      note_("armed, SYS_RUN_MANUAL: centre the sticks, then drive");
      break;
    case PadButton::kMode:
      if (state_ == DriveState::kManual) {
        Send({});
        if (target_.SelectAuto(true)) {
          state_ = DriveState::kAuto;
          note_("SYS_RUN_AUTO: the stick is not sent (mode returns to manual)");
        }
      } else if (state_ == DriveState::kAuto && target_.SelectAuto(false)) {
        state_ = DriveState::kManual;
        latched_ = true;
        note_("SYS_RUN_MANUAL: centre the sticks, then drive");
      }
      break;
  }
}

void GamepadDriver::Update(const PadFrame& frame) {
  if (state_ == DriveState::kQuit) return;
  if (!frame.present) {
    if (engaged()) {
      ++removals_;
      Stop(DriveState::kNoPad);
      note_("gamepad gone: stopped and disarmed; arm again once it is back");
    }
    state_ = DriveState::kNoPad;
    return;
  }
  if (state_ == DriveState::kNoPad) {
    state_ = DriveState::kDisarmed;
    note_("gamepad ready: press arm to drive");
  }
  for (const PadButton b : frame.presses) {
    Press(b);
    if (state_ == DriveState::kQuit) return;
  }
  if (state_ != DriveState::kManual) return;
  if (latched_ && frame.stick == Stick{}) latched_ = false;
  Send(latched_ ? Stick{} : frame.stick);
}

bool GamepadDriver::Finish() {
  Stop(DriveState::kQuit);
  return stop_ok_;
}

}  // namespace ugv::teleop
