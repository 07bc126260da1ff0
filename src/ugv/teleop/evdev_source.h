#pragma once
// A real gamepad through libevdev: /dev/input/eventN opened non-blocking, its
// identity, axes (absinfo ranges) and buttons read at open, events read with
// libevdev_next_event (a SYN_DROPPED is resynchronised by libevdev, so the state
// never goes stale after an overflow). The device going away (ENODEV, POLLHUP,
// any other read error) is a removal.

#include <memory>
#include <string>

#include "ugv/teleop/gamepad_source.h"

struct libevdev;

namespace ugv::teleop {

class EvdevSource final : public EventSource {
 public:
  /// Opens `path`; throws InputError naming it when it cannot be opened or is no
  /// evdev device.
  explicit EvdevSource(const std::string& path);
  ~EvdevSource() override;
  EvdevSource(const EvdevSource&) = delete;
  EvdevSource& operator=(const EvdevSource&) = delete;

  const GamepadDevice& device() const override { return device_; }
  ReadStatus Next(double timeout_s, InputEvent* event) override;
  std::string removed_reason() const override { return removed_; }
  bool replugable() const override { return true; }

 private:
  ReadStatus Removed(const std::string& why);
  int fd_ = -1;
  libevdev* dev_ = nullptr;
  bool syncing_ = false;
  GamepadDevice device_;
  std::string removed_;
};

/// True when the device has gamepad or joystick capabilities: absolute X and Y
/// axes and a gamepad (BTN_SOUTH...) or joystick (BTN_TRIGGER...) button.
bool HasGamepadCapabilities(const std::string& path);

/// The first /dev/input/eventN (in N order) in `dir` with gamepad capabilities, or
/// "" (devices that cannot be opened, e.g. for permissions, are skipped).
std::string FindGamepad(const std::string& dir = "/dev/input");

}  // namespace ugv::teleop
