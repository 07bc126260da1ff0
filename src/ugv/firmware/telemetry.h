#pragma once
// Telemetry (docs/firmware.md, "MAVLink"): what the firmware reports to the
// companion at telemetry_rate_hz, on its own schedule. Once a second HEARTBEAT
// (state, arming, mode flags) and SYS_STATUS (sensor health, prearm check); every
// tick the latest sample as HIGHRES_IMU, WHEEL_DISTANCE, UGV_MAG_HEADING and, when
// present, UGV_TRUTH, stamped with the uptime at which sensing took it; ten times
// a second SERVO_OUTPUT_RAW (the PWM written). The net_tx task's only.

#include <cstdint>

#include "ugv/firmware/commander.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/link_port.h"
#include "ugv/mavlink/frame.h"

namespace ugv::firmware {

/// What one tick of telemetry reports, read from the firmware when the tick is due.
struct TelemetrySnapshot {
  SensorData sensors;
  ActuationData actuation;
  SystemFlags flags;
  FsmState state = FsmState::kInit;
  mavlink::ParserStats parser;
  std::int64_t uptime_us = 0;  ///< at the tick
};

class Telemetry {
 public:
  /// rate_hz: ticks per second; wheel_radius_m: the sprockets' (WHEEL_DISTANCE).
  Telemetry(double rate_hz, double wheel_radius_m)
      : rate_hz_(rate_hz), wheel_radius_m_(wheel_radius_m) {}

  /// The first tick is due at first_us (monotonic), the heartbeat's.
  void Restart(std::int64_t first_us) {
    next_us_ = first_us;
    tick_ = 0;
  }
  bool due(std::int64_t now_us) const { return now_us >= next_us_; }
  /// When the next tick is due (monotonic).
  std::int64_t next_us() const { return next_us_; }
  /// Sends the messages of the tick due at now_us to `out` and schedules the next one
  /// period later; after an overrun of more than ten periods the schedule restarts at
  /// now_us (no burst of ticks to catch up).
  void Tick(std::int64_t now_us, const TelemetrySnapshot& snap, MessageSink& out);

 private:
  void SendHeartbeat(const TelemetrySnapshot& snap, MessageSink& out) const;
  void SendSample(const SensorData& s, MessageSink& out) const;

  const double rate_hz_, wheel_radius_m_;
  std::int64_t next_us_ = 0;
  int tick_ = 0;
};

}  // namespace ugv::firmware
