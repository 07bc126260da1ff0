#pragma once
// The pad as the teleop loop sees it: one source at a time (a device, found or
// given, or a recording), its reader and mapping, and hot-plug. When the pad goes
// away the next frame says so (present = false) at once; while there is none, the
// input directory is scanned every rescan_period_s (a periodic scan rather than
// inotify: udev creates the node before it sets its permissions, so a node seen
// the moment it appears may not open yet). A pad found again starts from its
// state at open (nothing from before the removal is kept).

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "ugv/teleop/gamepad_reader.h"
#include "ugv/teleop/gamepad_source.h"

namespace ugv::teleop {

struct PadOptions {
  std::string device;       ///< /dev/input/eventN; "" = the first device with gamepad capabilities
  std::string events_file;  ///< an evemu-record file replayed instead of a device
  std::string map_file;     ///< "" = the bundled mapping chosen by the device
  std::string input_dir = "/dev/input";
  double rescan_period_s = 0.5;
};

class PadLink {
 public:
  using Note = std::function<void(const std::string&)>;
  /// Loads --gamepad-map and the recording at once (InputError on either); a
  /// device that exists is opened now (InputError when it cannot be), a missing
  /// one is waited for.
  PadLink(PadOptions options, Note note);
  /// Reads what arrived within timeout_s (at least one wait) and returns the pad now.
  PadFrame Poll(double timeout_s);
  bool present() const { return source_ != nullptr; }
  /// A recording ended: no pad will come back.
  bool finished() const { return finished_; }
  const GamepadMap* map() const { return present() ? &map_ : nullptr; }
  std::string device_name() const { return name_; }  ///< the last pad opened ("": none yet)
  int removals() const { return removals_; }

 private:
  void Open(std::unique_ptr<EventSource> s);
  void Scan();
  PadOptions o_;
  Note note_;
  std::optional<GamepadMap> override_;
  std::unique_ptr<EventSource> source_;
  std::optional<GamepadReader> reader_;
  GamepadMap map_;
  bool finished_ = false;
  int removals_ = 0;
  std::string name_;
  std::chrono::steady_clock::time_point next_scan_{};
};

}  // namespace ugv::teleop
