#include "ugv/teleop/gamepad_reader.h"

#include <linux/input.h>

#include <algorithm>
#include <cmath>

namespace ugv::teleop {

double NormaliseAxis(int value, const AbsRange& range) {
  const double centre = 0.5 * (static_cast<double>(range.minimum) + range.maximum);
  const double half = 0.5 * (static_cast<double>(range.maximum) - range.minimum);
  if (!(half > 0.0)) return 0.0;
  return std::clamp((value - centre) / half, -1.0, 1.0);
}

GamepadReader::GamepadReader(const GamepadDevice& device) : ranges_(device.axes) {
  for (const auto& [code, range] : ranges_) {
    const auto it = device.initial.find(code);
    const int v = it != device.initial.end() ? it->second : (range.minimum + range.maximum) / 2;
    axes_[code] = NormaliseAxis(v, range);
  }
}

void GamepadReader::Apply(const InputEvent& e) {
  if (e.type == EV_ABS) {
    const auto it = ranges_.find(e.code);
    if (it != ranges_.end()) axes_[e.code] = NormaliseAxis(e.value, it->second);
  } else if (e.type == EV_KEY) {
    if (e.value == 0) {
      held_.erase(e.code);
    } else if (e.value == 1 && held_.insert(e.code).second) {
      presses_.push_back(e.code);  // 2 is the key's autorepeat: not a new press
    }
  }
}

double GamepadReader::Axis(int code) const {
  const auto it = axes_.find(code);
  return it == axes_.end() ? 0.0 : it->second;
}

bool GamepadReader::Held(int code) const { return held_.count(code) != 0; }

std::vector<int> GamepadReader::TakePresses() {
  std::vector<int> out;
  out.swap(presses_);
  return out;
}

PadFrame MakeFrame(GamepadReader& reader, const GamepadMap& map) {
  PadFrame f;
  f.present = true;
  f.stick = map.Shape(reader.Axis(map.forward.code), reader.Axis(map.turn.code));
  for (const int code : reader.TakePresses())
    if (const auto b = map.ButtonFor(code)) f.presses.push_back(*b);
  return f;
}

PadFrame JoyFrames::Update(const std::vector<float>& axes, const std::vector<int>& buttons) {
  auto axis = [&](int i) {
    return i >= 0 && static_cast<std::size_t>(i) < axes.size() ? static_cast<double>(axes[i]) : 0.0;
  };
  PadFrame f;
  f.present = true;
  f.stick = map_.Shape(std::clamp(axis(map_.forward.code), -1.0, 1.0),
                       std::clamp(axis(map_.turn.code), -1.0, 1.0));
  for (std::size_t i = 0; i < buttons.size(); ++i) {
    const bool was = i < previous_.size() && previous_[i] != 0;
    if (buttons[i] != 0 && !was)
      if (const auto b = map_.ButtonFor(static_cast<int>(i))) f.presses.push_back(*b);
  }
  previous_ = buttons;
  return f;
}

}  // namespace ugv::teleop
