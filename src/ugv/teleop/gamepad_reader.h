#pragma once
// The pad's state from its events (any EventSource, gamepad_source.h), and the
// frame the driver acts on: the stick shaped by the mapping and the mapped
// buttons pressed since the last frame. A sensor_msgs/Joy message (axes already
// -1..1, buttons 0/1, by index) gives the same frame (JoyFrames).

#include <map>
#include <set>
#include <vector>

#include "ugv/teleop/gamepad_map.h"
#include "ugv/teleop/gamepad_source.h"

namespace ugv::teleop {

/// value in [min, max] -> -1..1 (the centre of the range is 0), clamped.
double NormaliseAxis(int value, const AbsRange& range);

class GamepadReader {
 public:
  /// Starts from the device's axis values at open (all buttons up).
  explicit GamepadReader(const GamepadDevice& device);
  /// EV_ABS moves an axis, EV_KEY a button (a 0 -> 1 change is a press); others are ignored.
  void Apply(const InputEvent& e);
  double Axis(int code) const;  ///< -1..1; 0 for an axis the device does not have
  bool Held(int code) const;
  std::vector<int> TakePresses();  ///< buttons pressed since the last call, in order

 private:
  std::map<int, AbsRange> ranges_;
  std::map<int, double> axes_;
  std::set<int> held_;
  std::vector<int> presses_;
};

/// What the driver sees of the pad at one step.
struct PadFrame {
  bool present = false;
  Stick stick;  ///< shaped by the mapping (zero without a pad)
  std::vector<PadButton> presses;
};

/// The reader's state through the mapping (takes the reader's presses).
PadFrame MakeFrame(GamepadReader& reader, const GamepadMap& map);

/// sensor_msgs/Joy messages -> frames: axes and buttons by index (a mapping with
/// numbers, e.g. config/gamepads/joy_xbox.yaml); a button press is a 0 -> 1 change
/// between messages; an index beyond the arrays reads as 0.
class JoyFrames {
 public:
  explicit JoyFrames(GamepadMap map) : map_(std::move(map)) {}
  PadFrame Update(const std::vector<float>& axes, const std::vector<int>& buttons);
  const GamepadMap& map() const { return map_; }

 private:
  GamepadMap map_;
  std::vector<int> previous_;
};

}  // namespace ugv::teleop
