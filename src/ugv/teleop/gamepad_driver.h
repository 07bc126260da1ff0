#pragma once
// Driving from a gamepad (docs/firmware.md, "Driving with a gamepad"): the pad's
// frames (gamepad_reader.h) -> what the firmware session is asked to do.
//
//   no pad --(pad present)--> disarmed --(arm)--> manual <--(mode)--> auto
//   manual/auto --(disarm)--> disarmed;  any --(stop)--> quit
//   manual/auto --(pad gone)--> zero stick at once, stop sequence, no pad
//
// Nothing moves from a stale state: a pad that comes back (or a new one) finds
// the robot disarmed and must be armed again, and after arming (or coming back
// from auto) the stick is held at zero until it has been centred once (inside
// the dead band), so a stick held while arming does not start the robot.
// In auto the firmware takes its commands from elsewhere (the companion); the
// pad's stick is not sent (the zero stick keeps the link alive), its buttons are.

#include <functional>
#include <string>

#include "ugv/teleop/gamepad_reader.h"
#include "ugv/teleop/stick.h"

namespace ugv::teleop {

/// What the driver asks of the firmware session (TeleopSession, or a fake in tests).
class DriveTarget {
 public:
  virtual ~DriveTarget() = default;
  /// Arm and select SYS_RUN_MANUAL; throws std::runtime_error with the firmware's
  /// reason (leaving it disarmed).
  virtual void Engage() = 0;
  /// Zero stick, SYS_SAFE, disarm; false when the firmware did not confirm.
  virtual bool Disengage() = 0;
  virtual void SetStick(Stick s) = 0;
  /// SYS_RUN_AUTO (true) or SYS_RUN_MANUAL (false); false when refused.
  virtual bool SelectAuto(bool autonomous) = 0;
};

enum class DriveState { kNoPad, kDisarmed, kManual, kAuto, kQuit };
const char* ToString(DriveState s);

class GamepadDriver {
 public:
  using Note = std::function<void(const std::string&)>;
  GamepadDriver(DriveTarget& target, Note note) : target_(target), note_(std::move(note)) {}

  void Update(const PadFrame& frame);
  /// Stops the robot when it is armed (end of the session); the state becomes kQuit.
  bool Finish();

  DriveState state() const { return state_; }
  bool engaged() const { return state_ == DriveState::kManual || state_ == DriveState::kAuto; }
  Stick stick() const { return sent_; }
  bool centring() const { return latched_; }  ///< armed, waiting for a centred stick
  int presses() const { return presses_; }
  int engagements() const { return engagements_; }
  int removals_while_engaged() const { return removals_; }
  bool stop_confirmed() const { return stop_ok_; }  ///< every stop sequence was confirmed

 private:
  void Press(PadButton b);
  void Stop(DriveState next);
  void Send(Stick s);

  DriveTarget& target_;
  Note note_;
  DriveState state_ = DriveState::kNoPad;
  Stick sent_;
  bool latched_ = false;
  int presses_ = 0, engagements_ = 0, removals_ = 0;
  bool stop_ok_ = true;
};

}  // namespace ugv::teleop
