#pragma once
// The firmware runtime (docs/firmware.md, thesis §3.3): state machine, commander,
// GlobalData, logger, MAVLink link to the companion, failsafes and the
// magnetometer calibration, on top of the HAL only.
//
// Tasks: each loop of the runtime is a step function with a period (kTasks
// below); the core (firmware.cpp) has no thread of its own. The host runs each
// task on a thread (host/firmware_threads.cpp: Run); the microcontroller runs
// them on a fixed-priority run-to-completion scheduler driven by SysTick
// (mcu/common/scheduler.h). All stop cleanly on RequestStop.
//   sensing    (100 Hz)    HAL sensors -> GlobalData, logger queue, sensor health
//   actuation  (100 Hz)    state + commands -> PWM; link-loss failsafe
//   net_rx                 datagrams (UDP, UART) -> MAVLink parser/signing policy -> commands, ACKs
//   net_tx     (50 Hz)     telemetry and the outbox (ACK, STATUSTEXT) -> link
//   logger     (20 Hz)     queue -> storage (CSV, rotation)
//   supervise  (50 Hz)     calibration fit, failure recovery, reboot
//   shell, shell_tcp       the command line (shell.h; threads on the host only)
// Start() runs SYS_INIT and SYS_STARTUP before the tasks; Finish() after them.
//
// Failsafes (docs/firmware.md has the table):
//   link loss  armed in RUN_AUTO/RUN_MANUAL and no valid HEARTBEAT or command for
//              link_timeout_s -> PWM 0 at once, disarm, SYS_FAILSAFE_LINK,
//              STATUSTEXT; a valid HEARTBEAT again -> SYS_SAFE (disarmed).
//   sensor     a read fails or is non-finite in an operative state -> PWM 0,
//              disarm, SYS_FAILSAFE_SENSOR, STATUSTEXT; all sensors online for
//              sensor_recovery_s -> SYS_SAFE. Arming is refused while a sensor is
//              offline or the magnetometer is uncalibrated.
//   storage    the storage cannot be mounted at start -> SYS_FAILSAFE_STORAGE,
//              STATUSTEXT with the reason; arming is refused until a restart
//              mounts it. FirmwareOptions::storage_enabled = false runs without
//              any storage instead (no logging, calibration kept in memory).
// The sensing and actuation loops do not allocate after start-up.
//
// Scheduled commands: a SET_ACTUATOR_CONTROL_TARGET whose time_usec lies ahead
// of the firmware's uptime by at most kMaxScheduleAheadUs is held and applied
// at the actuation tick nearest that time (one pending command: a newer one
// replaces it, an immediate one cancels it); any other stamp (0, past, Unix
// time, far ahead) applies at the next tick. Telemetry samples (HIGHRES_IMU,
// WHEEL_DISTANCE, mag heading, truth) carry the uptime at which the sensing
// task took them, so a client can time its commands on the firmware's clock
// (`ugv record --firmware` does: every command starts at its slot's sample).

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#if !defined(UGV_BARE_METAL)
#include <thread>
#endif

#include "ugv/core/fixed_text.h"
#include "ugv/firmware/capacity.h"
#include "ugv/firmware/commander.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/logger.h"
#include "ugv/firmware/sync.h"
#include "ugv/mavlink/link.h"
#include "ugv/navigation/mag_calibration.h"

namespace ugv::firmware {

/// The furthest ahead a scheduled command may be stamped (µs of uptime).
inline constexpr std::int64_t kMaxScheduleAheadUs = 500'000;

struct FirmwareOptions {
  double sensing_rate_hz = 100.0;
  double actuation_rate_hz = 100.0;
  double telemetry_rate_hz = 50.0;
  double link_timeout_s = 0.5;        ///< T of the link-loss failsafe
  double sensor_recovery_s = 1.0;     ///< sensors online this long leave SYS_FAILSAFE_SENSOR
  double max_pwm_us = 20000.0;        ///< |PWM| clamp of every command
  double manual_max_pwm_us = 12000.0; ///< full stick in manual mode
  double wheel_radius_m = 0.025;      ///< sprocket radius for WHEEL_DISTANCE
  bool logger_enabled = true;
  /// false: no storage at all (never mounted): no logging, no stored calibration.
  /// true: a storage that cannot be mounted at start is a failure (SYS_FAILSAFE_STORAGE).
  bool storage_enabled = true;
  LoggerOptions logger;
  mavlink::LinkConfig link;           ///< our sysid/compid, signing key and policy
  // Magnetometer calibration: rotate in place until the gyro has integrated
  // calibration_turn_rad, collecting samples, then fit (mag_calibration.h).
  double calibration_pwm_us = 14000.0;
  double calibration_turn_rad = 7.0;  ///< a bit more than one turn
  double calibration_timeout_s = 40.0;
  const std::atomic<bool>* external_stop = nullptr;  ///< e.g. set by SIGINT/SIGTERM
};

enum class StopReason { kNone, kExternal, kReset, kInitFailed };

/// Why a request was refused: a fixed buffer, so refusals allocate nothing.
using Reason = FixedText<128>;

struct JitterStats {
  std::uint64_t samples = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;  ///< |actual period - nominal period|
};

/// One loop of the runtime: its nominal period (0 = event driven: as often as
/// the scheduler can) and its priority (higher runs first on the MCU; the
/// host's SCHED_FIFO priority when not 0).
struct TaskSpec {
  const char* name;
  std::int64_t period_us;
  int priority;
};
enum TaskId : int { kTaskSensing, kTaskActuation, kTaskReceive, kTaskSend, kTaskLogger, kTaskSupervise, kTaskCount };

/// Concurrent sessions of the shell server; one more is refused with a message.
inline constexpr int kMaxShellSessions = 8;

/// File of the magnetometer calibration in the storage.
inline constexpr const char* kCalibrationFile = "mag_calibration.json";
std::string CalibrationToJson(const MagFitResult& fit);
/// Parses the file; nullopt (with the reason) when malformed.
std::optional<MagCalibration> CalibrationFromJson(std::string_view text, std::string* reason);

class Firmware {
 public:
  Firmware(const Hal& hal, FirmwareOptions options);
  ~Firmware();
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  /// Runs SYS_INIT, SYS_STARTUP and then the tasks on threads until stopped
  /// (host only: host/firmware_threads.cpp).
  StopReason Run();
  void RequestStop(StopReason reason);
  bool running() const { return started_.load() && !stop_.load(); }
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

  // --- The tasks, for a scheduler (Run on the host, mcu/common on the MCU). ---
  /// Periods and priorities of the tasks (from the options), indexed by TaskId.
  std::array<TaskSpec, kTaskCount> tasks() const;
  /// SYS_INIT and SYS_STARTUP; the tasks may run afterwards. Returns whether the
  /// logger task has work (a mounted storage with logging on).
  bool Start();
  /// One period of sensing / actuation at monotonic time now_us.
  void SensingStep(std::int64_t now_us);
  void ActuationStep(std::int64_t now_us);
  /// One read of the link (waits up to timeout_ms; 0 polls) and its messages.
  void ReceiveStep(int timeout_ms);
  /// Sends the outbox, then telemetry when due; returns the monotonic time the
  /// next telemetry is due.
  std::int64_t SendStep(std::int64_t now_us);
  /// Writes the queued log records to the storage.
  void LoggerStep();
  /// Supervision: calibration fit, failure recovery, reboot, external stop.
  void SuperviseStep(std::int64_t now_us);
  /// After the tasks stopped: PWM 0, disarmed.
  StopReason Finish();

  // --- The API of the shell and of the MAVLink command handler. ---
  FsmState state() const { return state_.load(); }
  /// Requests an FSM transition; false (reason set) when not allowed.
  bool Request(FsmEvent event, Reason* reason = nullptr);
  ArmResult Arm();
  void Disarm();
  /// Starts the magnetometer calibration (SYS_SAFE, disarmed); false with a reason.
  bool StartCalibration(Reason* reason);
  std::string last_calibration_message() const;
  SystemFlags flags() const { return commander_.flags(); }
  SensorData sensors() const { return data_.sensors(); }
  ActuationData actuation() const { return data_.actuation(); }
  CommandData commands() const { return data_.commands(); }
  JitterStats sensing_jitter() const;
  void ResetJitterStats();
  double actuation_max_period_us() const { return actuation_max_period_us_.load(); }
  mavlink::LinkStats link_stats() const;
  mavlink::ParserStats parser_stats() const;
  std::uint64_t logger_dropped() const { return log_queue_.dropped(); }
  const Hal& hal() const { return hal_; }
  const FirmwareOptions& options() const { return options_; }
  /// Queues a STATUSTEXT for the companion (no allocation); a text longer than
  /// 50 characters goes out in MAVLink 2 chunks (up to kMaxStatusChunks).
  void Status(std::uint8_t severity, std::string_view text);
  static constexpr std::size_t kMaxStatusChunks = 8;
  std::int64_t uptime_us() const;
  /// Why the storage is not usable ("storage not mounted (path ...)"); empty when it is
  /// mounted or disabled.
  const std::string& storage_problem() const { return storage_problem_; }
  /// Open sessions of the shell server.
  int shell_sessions() const { return shell_sessions_.load(); }

 private:
  bool Transition(FsmEvent event);
  void EnterFailure(FsmEvent event, std::string_view text);
  void TerminalLoop();
  void ShellServerLoop();
  void FinishCalibration();
  void HandleMessage(const mavlink::FrameView& frame, const mavlink::Message& m);
  void HandleCommand(const mavlink::FrameView& frame, const mavlink::CommandLong& c);
  void Queue(const mavlink::Message& m);
  void PushOutboxLocked(const mavlink::Message& m);
  void SendTelemetry(std::int64_t now_us, int tick);
  void SendFrame(const mavlink::Message& m);
#if !defined(UGV_BARE_METAL)
  template <class Step>
  void StartThread(const char* name, Step step);
  void StopThreads();
  std::vector<std::thread> threads_;
#endif

  Hal hal_;
  FirmwareOptions options_;
  Commander commander_;
  GlobalData data_;
  RecordQueue log_queue_;
  mavlink::Link link_;
  mutable Mutex link_stats_mutex_;
  mavlink::LinkStats link_stats_snapshot_;
  mavlink::ParserStats parser_stats_snapshot_;

  std::atomic<FsmState> state_{FsmState::kInit};
  Mutex fsm_mutex_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::atomic<StopReason> stop_reason_{StopReason::kNone};
  std::int64_t start_us_ = 0;
  std::string storage_problem_;  ///< set in SYS_INIT, constant afterwards
  bool logging_ = false;         ///< set in SYS_INIT before the loops start
  std::atomic<int> shell_sessions_{0};
  std::atomic<std::uint16_t> status_id_{0};  ///< id of the last chunked STATUSTEXT

  // Calibration state: sensing collects, the supervisor fits.
  std::array<Eigen::Vector2d, kMaxCalSamples> cal_samples_{};
  std::size_t cal_count_ = 0;
  double cal_turned_rad_ = 0.0;
  std::int64_t cal_start_us_ = 0;
  enum CalPhase : int { kCalIdle, kCalCollecting, kCalCollected, kCalTimedOut };
  std::atomic<int> cal_phase_{kCalIdle};
  mutable Mutex cal_mutex_;
  MagCalibration calibration_;  ///< guarded by cal_mutex_ (read by sensing with try-free copy below)
  std::atomic<bool> calibration_valid_{false};
  FixedText<160> cal_message_;  ///< guarded by cal_mutex_
  std::atomic<std::int64_t> reboot_at_us_{0};

  // Outbox to the sender task.
  Mutex outbox_mutex_;
  Signal outbox_signal_;
  std::array<mavlink::Message, kOutboxCapacity> outbox_{};
  std::size_t outbox_head_ = 0, outbox_count_ = 0;

  // Sensing-period jitter histogram (10 µs bins), written by the sensing thread.
  std::array<std::atomic<std::uint32_t>, kJitterBins> jitter_bins_{};
  std::atomic<double> jitter_max_us_{0.0};
  std::atomic<double> actuation_max_period_us_{0.0};
  std::int64_t sensors_ok_since_us_ = 0;
  std::atomic<bool> realtime_sensing_{false};

  // State of the steps between periods.
  std::int64_t sensing_last_wake_us_ = 0, actuation_last_wake_us_ = 0;
  SensorData sensing_sample_;
  SystemFlags sensing_seen_;
  bool pwm_ok_seen_ = false;
  std::int64_t telemetry_next_us_ = 0;
  int telemetry_tick_ = 0;
  mavlink::StatustextAssembler console_texts_;  ///< the console shows each text whole
  std::unique_ptr<StorageLogger> logger_;
  std::array<LogRecord, 32> log_batch_{};
  bool logger_reported_ = false;

 public:
  /// Whether the OS granted real-time scheduling to the sensing thread.
  bool realtime_sensing() const { return realtime_sensing_.load(); }
};

}  // namespace ugv::firmware
