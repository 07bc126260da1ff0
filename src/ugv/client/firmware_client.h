#pragma once
// The one client of the firmware (docs/firmware.md, "Clients"): the session the
// companion, `ugv teleop` and the ROS bridge all run over MAVLink v2.
//
// A FirmwareClient owns a mavlink::Link on a datagram socket and two threads:
//   receive: datagrams -> Link::Receive -> the telemetry cache (Telemetry) is
//            updated, waiters are woken, and the caller's handlers are called with
//            each decoded message and each whole STATUSTEXT (chunks reassembled);
//   tick:    HEARTBEAT every heartbeat_period_s, and, while the keep-alive is on,
//            the last drive command (PWM or MANUAL_CONTROL) again whenever none was
//            sent for keepalive_period_s: the firmware's link-loss failsafe fires
//            after 0.5 s without a valid frame, which a 1 Hz heartbeat cannot hold
//            off. A drive command older than command_timeout_s is repeated as zero
//            (the stale-command rule), so a caller that stops commanding stops the
//            robot without losing the link.
// Sending is serialised by a mutex (Link::Pack is not reentrant). Only frames of
// the target system are taken.
//
// The start sequence (Start): the firmware's HEARTBEAT and first UGV_MAG_HEADING ->
// wait while it is still starting up -> magnetometer calibration (COMMAND_LONG
// 241) when it has none -> arm (400) -> the caller's on_armed hook -> mode (176).
// The stop sequence (Stop): zero drive command -> SYS_SAFE -> disarm.

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "ugv/client/wheel_speed.h"
#include "ugv/core/pose.h"
#include "ugv/io/datagram.h"
#include "ugv/mavlink/link.h"
#include "ugv/mavlink/system_mode.h"

namespace ugv::client {

using SteadyClock = std::chrono::steady_clock;

/// The signing timestamp of now (10 µs since 2015-01-01, from the system clock).
std::uint64_t SigningNow();

struct FirmwareClientConfig {
  mavlink::LinkConfig link;  ///< this end: system and component id, signing
  std::uint8_t target_system = 1;
  std::uint8_t target_component = mavlink::kCompIdAutopilot1;
  std::uint8_t heartbeat_type = mavlink::kMavTypeOnboardController;
  double heartbeat_period_s = 1.0;
  double ack_timeout_s = 1.0;  ///< per attempt of a COMMAND_LONG
  int command_attempts = 3;
  double keepalive_period_s = 0.2;  ///< < the firmware's link timeout (0.5 s)
  /// A drive command older than this is repeated as zero; infinity: held (teleop's stick).
  double command_timeout_s = std::numeric_limits<double>::infinity();
  double wheel_radius_m = 0.025;      ///< the firmware's WHEEL_DISTANCE radius
  double wheel_speed_period_s = 0.2;  ///< Telemetry::wheels: differences over >= this
  /// Waits (WaitFor, Start) return early when this is set (e.g. on SIGINT).
  const std::atomic<bool>* stop = nullptr;
};

/// The twin's ground truth (UGV_TRUTH, software in the loop only), firmware frame.
struct TruthTelemetry {
  std::uint64_t time_us = 0;
  Pose2 pose;
  double v_m_s = 0.0, omega_rad_s = 0.0, omega_left_rad_s = 0.0, omega_right_rad_s = 0.0;
};

/// The last WHEEL_DISTANCE: cumulative track travel at the firmware's time since boot.
struct WheelDistanceSample {
  std::uint64_t time_us = 0;
  double left_m = 0.0, right_m = 0.0;
  SteadyClock::time_point received{};  ///< when it arrived here
};

/// What the firmware last told this client.
struct Telemetry {
  bool heartbeat = false;  ///< at least one HEARTBEAT
  std::uint64_t heartbeats = 0;
  SteadyClock::time_point last_heartbeat{};
  std::uint32_t mode = 0;  ///< HEARTBEAT custom_mode (mavlink::SystemMode)
  bool armed = false;
  std::uint8_t system_status = 0;
  bool any_message = false;
  SteadyClock::time_point last_message{};  ///< any accepted frame of the firmware
  bool signed_frames = false;              ///< the firmware signs (it may require signed commands)
  std::optional<bool> mag_calibrated;      ///< from UGV_MAG_HEADING
  double mag_heading_rad = NAN;            ///< the last calibrated heading
  std::optional<WheelSpeeds> wheels;       ///< over >= wheel_speed_period_s
  std::optional<WheelDistanceSample> wheel_distance;
  std::optional<TruthTelemetry> truth;
  std::string statustext;  ///< the newest whole STATUSTEXT
  std::uint64_t statustexts = 0;
  /// A failure state or a "FAILSAFE" text was seen (and the first such, named).
  bool failure_seen = false;
  std::string failure_text;

  bool InMode(mavlink::SystemMode m) const { return heartbeat && mode == mavlink::ToCustomMode(m); }
  std::string ModeName() const { return mavlink::CustomModeName(mode); }
  double SecondsSinceMessage() const;  ///< infinity before the first
};

struct CommandResult {
  std::optional<std::uint8_t> result;  ///< MAV_RESULT; nullopt: no COMMAND_ACK at all
  /// Not accepted: the firmware's STATUSTEXT after the ACK (or "COMMAND_ACK result
  /// N"); no ACK: "no COMMAND_ACK for WHAT", with a hint when the firmware signs and
  /// this end has no key.
  std::string reason;
  bool accepted() const { return result && *result == mavlink::kResultAccepted; }
};
/// "ACCEPTED", "DENIED", ..., "no answer".
std::string ResultName(const std::optional<std::uint8_t>& result);

struct StartOptions {
  mavlink::SystemMode mode = mavlink::SystemMode::kRunAuto;
  double link_wait_s = 10.0;     ///< for the first HEARTBEAT and UGV_MAG_HEADING
  double startup_wait_s = 10.0;  ///< while the firmware is in SYS_INIT / SYS_STARTUP
  bool calibrate = true;         ///< calibrate the magnetometer when it has none
  double calibration_timeout_s = 60.0;
  double settle_s = 0.5;  ///< after the calibration turn (the robot coasts)
  /// Called after arming, before the mode switch (anchor the mission frame, start
  /// the keep-alive with a zero command).
  std::function<void()> on_armed;
  /// Progress for a person (calibration start and outcome).
  std::function<void(const std::string&)> progress;
};

struct StartResult {
  /// "" when the firmware is armed in the mode; else "no-link", "calibration-failed",
  /// "arming-refused", "mode-refused" or "interrupted".
  std::string failure;
  std::string message;  ///< why, in words (the firmware's reason when it gave one)
  bool calibrated_here = false;
  std::string calibration_message;  ///< the firmware's "calibration done: ..." text
  bool armed = false;               ///< this start armed the firmware (Stop disarms it)
  bool ok() const { return failure.empty(); }
};

struct StopResult {
  CommandResult safe, disarm;
  bool armed_after = false;  ///< the firmware's next HEARTBEAT still says armed
  bool in_failure = false;   ///< the firmware was in a failure state when SYS_SAFE was asked for
  /// SYS_SAFE (or a failure state, which has stopped and disarmed by itself) and disarmed.
  bool ok = false;
};

struct ClientCounters {
  std::uint64_t accepted = 0, bad_checksum = 0, dropped_unsigned = 0, dropped_bad_signature = 0,
                sent = 0;
};

class FirmwareClient {
 public:
  /// Called on the receive thread, after the cache is updated, without the
  /// client's lock held (a handler may read telemetry() or send).
  using MessageHandler = std::function<void(const mavlink::FrameView&, const mavlink::Message&)>;
  using TextHandler = std::function<void(std::uint8_t severity, const std::string& text)>;

  /// Starts the threads; throws InputError on a bad configuration.
  FirmwareClient(io::DatagramSocket& socket, FirmwareClientConfig config,
                 MessageHandler on_message = {}, TextHandler on_text = {});
  ~FirmwareClient();  ///< stops the threads (no stop sequence: call Stop first)
  FirmwareClient(const FirmwareClient&) = delete;
  FirmwareClient& operator=(const FirmwareClient&) = delete;

  Telemetry telemetry() const;
  /// Waits until pred(telemetry) holds (true), or timeout_s / the stop flag (false).
  bool WaitFor(const std::function<bool(const Telemetry&)>& pred, double timeout_s,
               bool interruptible = true);
  bool stop_requested() const { return config_.stop != nullptr && config_.stop->load(); }

  /// COMMAND_LONG with ACK wait and retries (attempts x ack timeout; defaults from
  /// the configuration). Not interruptible: a stop sequence must get through.
  CommandResult Command(std::uint16_t command, const std::array<float, 7>& params,
                        const std::string& what, double ack_timeout_s = -1.0, int attempts = -1);
  CommandResult Arm(bool arm, double ack_timeout_s = -1.0, int attempts = -1);
  CommandResult SetMode(mavlink::SystemMode mode, double ack_timeout_s = -1.0, int attempts = -1);
  CommandResult CalibrateMagnetometer();

  StartResult Start(const StartOptions& options);
  /// Zero drive command, SYS_SAFE, disarm (each with the given ACK timeout and attempts).
  StopResult Stop(double ack_timeout_s = -1.0, int attempts = -1);

  /// SET_ACTUATOR_CONTROL_TARGET (controls = PWM / 20000), sent now; the keep-alive's
  /// command. at_uptime_us = 0 applies it at once; a time on the firmware's clock
  /// (its uptime, as the telemetry stamps, at most 0.5 s ahead) has the firmware
  /// apply it then (firmware.h, "Scheduled commands"; repeats keep the time).
  void SendPwm(double pwm_left_us, double pwm_right_us, std::uint64_t at_uptime_us = 0);
  /// MANUAL_CONTROL (x = throttle, r = steering, -1000..1000) now; the keep-alive's command.
  void SendManualControl(std::int16_t x, std::int16_t r);
  /// Repeats the last drive command every keepalive_period_s (see the header comment).
  void SetKeepAlive(bool on);
  /// Any other message, now.
  void Send(const mavlink::Message& m);

  ClientCounters counters() const;
  const FirmwareClientConfig& config() const { return config_; }

 private:
  void ReceiveLoop(const std::stop_token& st);
  void TickLoop(const std::stop_token& st);
  void Handle(const mavlink::FrameView& f, const mavlink::Message& m);
  void SendDrive(const mavlink::Message& m, bool zero);
  std::string NoAck(const std::string& what) const;

  io::DatagramSocket& socket_;
  FirmwareClientConfig config_;
  MessageHandler on_message_;
  TextHandler on_text_;
  mavlink::Link link_;
  mavlink::StatustextAssembler texts_;  // receive thread only
  WheelSpeedEstimator wheels_;          // receive thread only

  std::mutex send_mutex_;  // Link::Pack
  std::atomic<std::uint64_t> sent_{0};

  std::mutex drive_mutex_;  // the drive command and the keep-alive
  bool keepalive_ = false;
  std::optional<mavlink::Message> drive_;  ///< the last drive command, as sent
  SteadyClock::time_point drive_at_{};     ///< when it was commanded (not repeated)
  SteadyClock::time_point drive_sent_at_{};

  mutable std::mutex mutex_;  // the cache
  std::condition_variable changed_;
  Telemetry t_;
  std::map<std::uint16_t, std::pair<std::uint8_t, std::uint64_t>> acks_;  ///< result, count
  mavlink::LinkStats stats_;
  mavlink::ParserStats parser_;

  std::mutex command_mutex_;  // one COMMAND_LONG in flight
  std::jthread rx_, tick_;
};

}  // namespace ugv::client
