#pragma once
// `ugv teleop --gamepad [DEVICE]` (docs/firmware.md, "Driving with a gamepad"):
// the pad (or a recorded event stream, --gamepad-events) through the library's
// PadLink and GamepadDriver (ugv/teleop/) into the same TeleopSession as the
// keyboard; a status line on a terminal, the summary at the end.

#include <string>

#include "ugv/teleop/pad_link.h"
#include "ugv/teleop/teleop_session.h"

namespace ugv::cli {

struct GamepadRun {
  ::ugv::teleop::PadOptions pad;
  double connect_timeout_s = 10.0;
  std::string no_link;  ///< the error when the firmware never answers
  bool json = false;
};

/// Runs until the stop button, Ctrl-C, or the end of a recording; 0 when every
/// stop sequence was confirmed, else throws std::runtime_error.
int RunGamepadTeleop(const GamepadRun& run, ::ugv::teleop::TeleopSession& session);

}  // namespace ugv::cli
