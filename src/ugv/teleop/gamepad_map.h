#pragma once
// How a gamepad drives (docs/firmware.md, "Driving with a gamepad"): which axes
// are forward and turn, which buttons arm, disarm, switch the mode and stop, and
// the shaping of a stick value v in -1..1 (after the axis' inversion):
//
//   u = 0                                         for |v| <= d   (dead band d)
//   u = (|v| - d) / (1 - d)                       otherwise, then
//   s = sign(v) · L · ((1 - e) u + e u³)          (expo e, limit L)
//
// so the shaped value is continuous at the dead band's edge, reaches ±L at full
// stick and, with e > 0, is gentler near the centre. The stick sent is
// round(1000 s) (MANUAL_CONTROL units), forward with speed_limit, turn with
// turn_limit.
//
// A mapping is a YAML file (config/gamepads/*.yaml are the bundled ones); axes
// and buttons are evdev code names (ABS_Y, BTN_START) or numbers (the evdev code,
// or for sensor_msgs/Joy the index into its axes / buttons arrays).

#include <optional>
#include <string>
#include <vector>

#include "ugv/teleop/stick.h"

namespace ugv::teleop {

struct AxisMap {
  int code = -1;  ///< evdev ABS_* code, or a Joy axes index
  bool invert = false;
};

/// What a device says about itself (evdev's name and USB/Bluetooth ids).
struct DeviceIdentity {
  std::string name;
  int vendor = 0, product = 0;
};

/// One rule of a mapping's `match:` list: every field given must hold (the name
/// as a case-insensitive substring).
struct DeviceMatch {
  std::optional<int> vendor, product;
  std::string name;
  bool Matches(const DeviceIdentity& d) const;
};

enum class PadButton { kArm, kDisarm, kMode, kStop };
const char* ToString(PadButton b);

struct GamepadMap {
  std::string name;  ///< "xbox", ...
  std::string file;  ///< where it was read from
  std::vector<DeviceMatch> match;
  AxisMap forward, turn;
  int arm_button = -1, disarm_button = -1, stop_button = -1;
  int mode_button = -1;      ///< optional (-1: none)
  double dead_band = 0.08;   ///< d, fraction of full stick, 0..0.9
  double expo = 0.3;         ///< e, 0 (linear) .. 1 (cubic)
  double speed_limit = 1.0;  ///< L for forward, 0 < L <= 1
  double turn_limit = 1.0;   ///< L for turn, 0 < L <= 1

  /// The button a code belongs to, if any.
  std::optional<PadButton> ButtonFor(int code) const;
  /// The stick for raw axis values (each -1..1, before inversion).
  Stick Shape(double forward_raw, double turn_raw) const;
};

/// The shaping of the header comment for one value (dead band d, expo e, limit L).
double ShapeAxis(double v, double dead_band, double expo, double limit);

/// Reads a mapping file; throws InputError "FILE (line N): 'key': ..." naming the
/// key and line of anything wrong (unknown keys, an unknown code name, a value
/// out of its range, a button used twice).
GamepadMap LoadGamepadMap(const std::string& path);

/// The directory of the bundled mappings (config/gamepads).
std::string BundledGamepadMapDir();
/// The bundled mappings for evdev devices, in the order they are tried
/// (xbox, dualshock, generic: the last matches every device).
std::vector<GamepadMap> BundledGamepadMaps();
/// The first bundled mapping whose `match:` fits the device (the generic one otherwise).
GamepadMap ChooseGamepadMap(const DeviceIdentity& d);

}  // namespace ugv::teleop
