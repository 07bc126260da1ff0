#pragma once
// The seam between joy_teleop_node (C++17, ROS) and the project's teleop layer
// (C++20: ugv/teleop/, the same mapping, driver and TeleopSession as `ugv
// teleop --gamepad`). Plain values only, as firmware_link.h; joy_link.cpp is C++20.
//
// JoyTeleop: sensor_msgs/Joy arrays (OnJoy, from the subscriber's thread) ->
// JoyFrames (mapping by index, config/gamepads/joy_xbox.yaml by default) ->
// GamepadDriver -> TeleopSession (MANUAL_CONTROL held at 10 Hz in SYS_RUN_MANUAL).
// Step() runs the driver on the node's loop: no Joy for joy_timeout_s is the pad
// gone (zero stick at once, the stop sequence; the joy package publishes at its
// autorepeat_rate while a stick is held, so a silent /joy is a lost pad), and a
// /joy that comes back finds the robot disarmed: arm again.
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "firmware_link.h"

namespace ugv_bridge {

struct JoyTeleopConfig {
  std::string udp_local = "127.0.0.1:14550";   ///< where telemetry arrives
  std::string udp_remote = "127.0.0.1:14556";  ///< the firmware (its --udp-local)
  std::string signing_key_file;
  std::string mapping_file;    ///< "" = config/gamepads/joy_xbox.yaml
  double joy_timeout_s = 0.5;  ///< no Joy this long: the pad is gone
  double connect_timeout_s = 30.0;
  const std::atomic<bool>* stop = nullptr;  ///< ends waits (SIGINT)
};

class JoyTeleop {
 public:
  /// Throws LinkError (one line naming the parameter or file:line) on bad configuration.
  JoyTeleop(const JoyTeleopConfig& config, std::function<void(const std::string&)> note);
  ~JoyTeleop();
  /// Waits for the firmware's HEARTBEAT; throws LinkError when none comes.
  void Connect();
  /// A Joy message (any thread): button presses are kept until the next Step.
  void OnJoy(const std::vector<float>& axes, const std::vector<int>& buttons);
  /// One step of the driver (the node's loop thread; may block while arming).
  void Step();
  /// Zero stick, SYS_SAFE, disarm when armed; false when the firmware did not confirm.
  bool Finish();
  bool quit() const;          ///< the stop button was pressed
  std::string state() const;  ///< "no pad", "disarmed", "manual", "auto", "quit"
  FwHeartbeat heartbeat() const;
  std::optional<FwTruth> truth() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ugv_bridge
