#pragma once
// Where gamepad events come from (docs/firmware.md, "Driving with a gamepad"):
// a real device (/dev/input/eventN through libevdev, evdev_source.h) or a
// recorded event stream replayed in real time. Both are an EventSource, so the
// reader (gamepad_reader.h) and everything after it run the same code for both.
//
// The recording format is evemu-record's (evemu-tools), so a real pad recorded
// with `evemu-record /dev/input/eventN > pad.evemu` replays as it was driven.
// The lines read (others, e.g. the B:, P:, L:, S: bit masks, are skipped):
//   # ...                          comment (also after a line's fields)
//   N: NAME                        the device name
//   I: BUS VENDOR PRODUCT VERSION  ids, 4 hex digits each
//   A: CODE MIN MAX FUZZ FLAT [RES]  an absolute axis (CODE hex, the rest decimal)
//   E: SEC.USEC TYPE CODE VALUE    an event (TYPE, CODE 4 hex digits, VALUE decimal)
// Event times are seconds from the start of the recording. The end of the
// recording is the pad going away (a removal), so a recording that ends while a
// stick is pushed tests the removal path.

#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "ugv/teleop/gamepad_map.h"

namespace ugv::teleop {

struct AbsRange {
  int minimum = -32768, maximum = 32767, fuzz = 0, flat = 0;
};

/// A gamepad as opened: identity, axes with their ranges, initial axis values, buttons.
struct GamepadDevice {
  std::string path;  ///< /dev/input/eventN or the recording's file name
  DeviceIdentity id;
  std::map<int, AbsRange> axes;  ///< by ABS_* code
  std::map<int, int> initial;    ///< axis values when opened
  std::set<int> buttons;         ///< KEY_*/BTN_* codes it has (empty: unknown)
};

struct InputEvent {
  double time_s = 0.0;
  int type = 0, code = 0, value = 0;  ///< as struct input_event
};

enum class ReadStatus { kEvent, kTimeout, kRemoved };

class EventSource {
 public:
  virtual ~EventSource() = default;
  virtual const GamepadDevice& device() const = 0;
  /// The next event, waiting at most timeout_s (0: only what is there). kRemoved:
  /// the pad is gone for good (unplugged, a read error, the end of a recording);
  /// removed_reason() says which.
  virtual ReadStatus Next(double timeout_s, InputEvent* event) = 0;
  virtual std::string removed_reason() const = 0;
  /// A real device can be plugged in again (a rescan may find it); a recording cannot.
  virtual bool replugable() const = 0;
};

/// An evemu-record file replayed in real time from the first Next() on.
class RecordedEventSource final : public EventSource {
 public:
  /// Throws InputError "FILE:LINE: ..." on a malformed line, a missing file or one
  /// without a device name.
  explicit RecordedEventSource(const std::string& path);
  const GamepadDevice& device() const override { return device_; }
  ReadStatus Next(double timeout_s, InputEvent* event) override;
  std::string removed_reason() const override;
  bool replugable() const override { return false; }
  std::size_t size() const { return events_.size(); }

 private:
  using Clock = std::chrono::steady_clock;
  GamepadDevice device_;
  std::vector<InputEvent> events_;
  std::size_t next_ = 0;
  bool started_ = false;
  Clock::time_point start_{};
};

/// The events of an evemu-record text (for tests and the fuzz-free parser check);
/// `where` names it in errors.
void ParseEvemu(const std::string& text, const std::string& where, GamepadDevice* device,
                std::vector<InputEvent>* events);

}  // namespace ugv::teleop
