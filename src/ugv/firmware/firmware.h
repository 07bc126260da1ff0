#pragma once
// The firmware runtime (docs/firmware.md, thesis §3.3): state machine, commander,
// GlobalData, logger, MAVLink link to the companion, failsafes and the
// magnetometer calibration, on top of the HAL only.
//
// Tasks: each loop of the runtime is a step function with a period (tasks()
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
// Scheduled commands (command_handler.h): a SET_ACTUATOR_CONTROL_TARGET whose
// time_usec lies ahead of the firmware's uptime by at most kMaxScheduleAheadUs is
// held and applied at the actuation tick nearest that time; any other stamp
// applies at the next tick. Telemetry samples (HIGHRES_IMU, WHEEL_DISTANCE, mag
// heading, truth) carry the uptime at which the sensing task took them, so a
// client can time its commands on the firmware's clock (`ugv record --firmware`
// does: every command starts at its slot's sample).
//
// Parts (each owns its state; Firmware composes them into the tasks):
//   StateMachine (fsm.h)        the current state, transitions under a lock
//   Commander (commander.h)     system flags, arming checks
//   GlobalData (global_data.h)  the latest sample, actuation and commands
//   Outbox (outbox.h)           ACKs and STATUSTEXTs queued for net_tx
//   LinkPort (link_port.h)      the MAVLink link on the HAL's socket, its counters
//   CommandHandler              MAVLink messages -> commands, requests, ACKs
//   Telemetry (telemetry.h)     what net_tx reports, on its schedule
//   MagCalibrator               the calibration in use and a calibration run
//   SensorHealth (sensing.h)    sensor online flags and recovery time
//   JitterMonitor               timing statistics of sensing and actuation
//   RecordQueue (logger.h)      sensing/actuation records for the logger task
// and the pure rules ReadSensors (sensing.h), MixPwm (actuation.h) and the
// calibration file's format (calibration_file.h).

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#if !defined(UGV_BARE_METAL)
#include <thread>
#endif

#include "ugv/firmware/calibration_file.h"  // the file a user prepares for the firmware
#include "ugv/firmware/command_handler.h"
#include "ugv/firmware/commander.h"
#include "ugv/firmware/fsm.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/jitter_monitor.h"
#include "ugv/firmware/link_port.h"
#include "ugv/firmware/logger.h"
#include "ugv/firmware/mag_calibrator.h"
#include "ugv/firmware/outbox.h"
#include "ugv/firmware/sensing.h"
#include "ugv/firmware/telemetry.h"
#include "ugv/mavlink/link.h"

namespace ugv::firmware {

struct FirmwareOptions {
  double sensing_rate_hz = 100.0;
  double actuation_rate_hz = 100.0;
  double telemetry_rate_hz = 50.0;
  double link_timeout_s = 0.5;         ///< T of the link-loss failsafe
  double sensor_recovery_s = 1.0;      ///< sensors online this long leave SYS_FAILSAFE_SENSOR
  double max_pwm_us = 20000.0;         ///< |PWM| clamp of every command
  double manual_max_pwm_us = 12000.0;  ///< full stick in manual mode
  double wheel_radius_m = 0.025;       ///< sprocket radius for WHEEL_DISTANCE
  bool logger_enabled = true;
  /// false: no storage at all (never mounted): no logging, no stored calibration.
  /// true: a storage that cannot be mounted at start is a failure (SYS_FAILSAFE_STORAGE).
  bool storage_enabled = true;
  LoggerOptions logger;
  mavlink::LinkConfig link;  ///< our sysid/compid, signing key and policy
  // Magnetometer calibration: rotate in place until the gyro has integrated
  // calibration_turn_rad, collecting samples, then fit (mag_calibration.h).
  double calibration_pwm_us = 14000.0;
  double calibration_turn_rad = 7.0;  ///< a bit more than one turn
  double calibration_timeout_s = 40.0;
  const std::atomic<bool>* external_stop = nullptr;  ///< e.g. set by SIGINT/SIGTERM
};

enum class StopReason { kNone, kExternal, kReset, kInitFailed };

/// One loop of the runtime: its nominal period (0 = event driven: as often as
/// the scheduler can) and its priority (higher runs first on the MCU; the
/// host's SCHED_FIFO priority when not 0).
struct TaskSpec {
  const char* name;
  std::int64_t period_us;
  int priority;
};
enum TaskId : int {
  kTaskSensing,
  kTaskActuation,
  kTaskReceive,
  kTaskSend,
  kTaskLogger,
  kTaskSupervise,
  kTaskCount
};

/// Concurrent sessions of the shell server; one more is refused with a message.
inline constexpr int kMaxShellSessions = 8;

// The command handler's requests (CommandTarget) are the firmware's own API:
// privately, so that only the handler sees the interface.
class Firmware final : private CommandTarget {
 public:
  Firmware(const Hal& hal, FirmwareOptions options);
  ~Firmware() override;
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
  FsmState state() const { return fsm_.state(); }
  /// Requests an FSM transition; false (reason set) when not allowed.
  bool Request(FsmEvent event, Reason* reason = nullptr) override;
  ArmResult Arm() override;
  void Disarm() override;
  bool armed() const override { return commander_.armed(); }
  /// Starts the magnetometer calibration (SYS_SAFE, disarmed); false with a reason.
  bool StartCalibration(Reason* reason) override;
  std::string last_calibration_message() const { return calibrator_.message(); }
  SystemFlags flags() const { return commander_.flags(); }
  SensorData sensors() const { return data_.sensors(); }
  ActuationData actuation() const { return data_.actuation(); }
  CommandData commands() const { return data_.commands(); }
  JitterStats sensing_jitter() const { return jitter_.sensing_jitter(); }
  void ResetJitterStats() { jitter_.Reset(); }
  double actuation_max_period_us() const { return jitter_.actuation_max_period_us(); }
  mavlink::LinkStats link_stats() const { return link_.stats(); }
  mavlink::ParserStats parser_stats() const { return link_.parser_stats(); }
  std::uint64_t logger_dropped() const { return log_queue_.dropped(); }
  const Hal& hal() const { return hal_; }
  const FirmwareOptions& options() const { return options_; }
  /// Queues a STATUSTEXT for the companion (no allocation); a text longer than
  /// 50 characters goes out in MAVLink 2 chunks (up to kMaxStatusChunks).
  void Status(std::uint8_t severity, std::string_view text) { outbox_.Status(severity, text); }
  static constexpr std::size_t kMaxStatusChunks = Outbox::kMaxStatusChunks;
  std::int64_t uptime_us() const;
  /// Why the storage is not usable ("storage not mounted (path ...)"); empty when it is
  /// mounted or disabled.
  const std::string& storage_problem() const { return storage_problem_; }
  /// Open sessions of the shell server.
  int shell_sessions() const { return shell_sessions_.load(); }
  /// Whether the OS granted real-time scheduling to the sensing thread.
  bool realtime_sensing() const { return realtime_sensing_.load(); }

 private:
  /// SYS_INIT: storage, sensors, calibration, commander, logger. Returns whether
  /// the storage failed (it was required and could not be mounted).
  bool SysInit();
  void EnterFailure(FsmEvent event, std::string_view text);
  void FinishCalibration();
  TelemetrySnapshot TelemetryNow(std::int64_t now_us) const;
  void TerminalLoop();
  void ShellServerLoop();
#if !defined(UGV_BARE_METAL)
  template <class Step>
  void StartThread(const char* name, Step step);
  void StopThreads();
  std::vector<std::thread> threads_;
#endif

  Hal hal_;
  FirmwareOptions options_;
  // The parts (their headers say which task touches what).
  Commander commander_;
  StateMachine fsm_;
  GlobalData data_;
  RecordQueue log_queue_;
  Outbox outbox_;
  LinkPort link_;
  CommandHandler commands_;
  Telemetry telemetry_;
  MagCalibrator calibrator_;
  SensorHealth health_;
  JitterMonitor jitter_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::atomic<StopReason> stop_reason_{StopReason::kNone};
  std::int64_t start_us_ = 0;
  std::string storage_problem_;      ///< set in SYS_INIT, constant afterwards
  std::string calibration_problem_;  ///< a refused calibration file; set in SYS_INIT
  bool logging_ = false;             ///< set in SYS_INIT before the loops start
  std::atomic<int> shell_sessions_{0};
  std::atomic<bool> realtime_sensing_{false};

  // State of the steps between periods.
  SensorData sensing_sample_;  ///< the sensing task's (its seq counts the samples)
  bool pwm_ok_seen_ = false;   ///< the actuation task's: the last PWM write's result
  mavlink::StatustextAssembler console_texts_;  ///< the console shows each text whole
  std::unique_ptr<StorageLogger> logger_;
  std::array<LogRecord, 32> log_batch_{};
  bool logger_reported_ = false;
};

}  // namespace ugv::firmware
