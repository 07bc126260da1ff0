#include "ugv/firmware/firmware.h"

#include <fmt/format.h>

#include <cstdio>
#include <utility>

#include "ugv/core/error.h"
#include "ugv/firmware/actuation.h"

namespace ugv::firmware {

namespace mav = ugv::mavlink;

namespace {

// The HAL's required parts, checked before any part is built on them.
const Hal& Checked(const Hal& hal) {
  UGV_DEMAND(hal.clock && hal.pwm && hal.encoders && hal.imu && hal.magnetometer && hal.storage &&
             hal.socket && hal.platform);
  return hal;
}

std::int64_t PeriodUs(double hz) { return static_cast<std::int64_t>(1e6 / hz); }

}  // namespace

// --- Construction, requests. ---

Firmware::Firmware(const Hal& hal, FirmwareOptions options)
    : hal_(Checked(hal)),
      options_(std::move(options)),
      link_(options_.link, *hal_.clock, *hal_.socket),
      commands_(*hal_.clock, data_, outbox_, *this, options_.link.sysid, options_.max_pwm_us),
      telemetry_(options_.telemetry_rate_hz, options_.wheel_radius_m),
      calibrator_(options_.calibration_turn_rad, options_.calibration_timeout_s) {}

void Firmware::RequestStop(StopReason reason) {
  StopReason expected = StopReason::kNone;
  stop_reason_.compare_exchange_strong(expected, reason);
  stop_.store(true);
  outbox_.Wake();
}

std::int64_t Firmware::uptime_us() const { return hal_.clock->MonotonicUs() - start_us_; }

bool Firmware::Request(FsmEvent event, Reason* reason) {
  const FsmState from = state();
  if (!fsm_.Transition(event)) {
    if (reason) reason->Format("{} not allowed in {}", ToString(event), ToString(from));
    return false;
  }
  // Leaving a running state by request stops the motors through the state;
  // going back to SYS_SAFE also disarms, as a new mission starts from SAFE.
  if (state() == FsmState::kSafe) commander_.Disarm();
  return true;
}

ArmResult Firmware::Arm() {
  ArmResult r = commander_.TryArm(state());
  // The storage's reason names the path: storage_problem_ lives as long as the firmware.
  if (!r.ok && r.reason == kArmRefusalStorage && !storage_problem_.empty()) {
    r.reason = storage_problem_;
  }
  if (!r.ok && r.reason == kArmRefusalUncalibrated && !calibration_problem_.empty()) {
    r.reason = calibration_problem_;
  }
  return r;
}

void Firmware::Disarm() { commander_.Disarm(); }

void Firmware::EnterFailure(FsmEvent event, std::string_view text) {
  if (!fsm_.Transition(event)) return;
  commander_.Disarm();
  Status(mav::kSeverityCritical, text);
}

// --- Start: SYS_INIT, SYS_STARTUP; Finish; supervision. ---

std::array<TaskSpec, kTaskCount> Firmware::tasks() const {
  return {{{"sensing", PeriodUs(options_.sensing_rate_hz), 80},
           {"actuation", PeriodUs(options_.actuation_rate_hz), 79},
           {"net_rx", 0, 0},
           {"net_tx", PeriodUs(options_.telemetry_rate_hz), 0},
           {"logger", 50000, 0},
           {"supervise", 20000, 0}}};
}

bool Firmware::SysInit() {
  // A storage that cannot be mounted is a failure (reported once the link is up, Start).
  bool mounted = false;
  storage_problem_.clear();
  if (options_.storage_enabled) {
    std::string reason;
    mounted = hal_.storage->Mount(&reason);
    if (!mounted) storage_problem_ = fmt::format("{} ({})", kArmRefusalStorage, reason);
  }
  const bool storage_failed = options_.storage_enabled && !mounted;
  EncoderReading enc;
  ImuReading imu;
  MagReading mag;
  const bool enc_ok = hal_.encoders->Read(enc), imu_ok = hal_.imu->Read(imu),
             mag_ok = hal_.magnetometer->Read(mag);
  bool calibrated = false;
  calibration_problem_.clear();
  if (mounted) {
    std::string refusal;
    calibrated = calibrator_.Load(*hal_.storage, &refusal);
    if (!refusal.empty())
      calibration_problem_ = fmt::format("{} ({})", kArmRefusalUncalibrated, refusal);
  } else if (!options_.storage_enabled) {
    calibrator_.SetUncalibrated(
        "no storage: run `calibration` (the result is kept in memory only)");
  } else {
    CalibrationMessage why;
    calibrator_.SetUncalibrated(why.Format("no calibration: {}", storage_problem_));
  }
  commander_.Update([&](SystemFlags& f) {
    f = SystemFlags{};
    f.storage_mounted = mounted;
    f.storage_failed = storage_failed;
    f.encoders_online = enc_ok;
    f.imu_online = imu_ok;
    f.magnetometer_online = mag_ok;
    f.magnetometer_calibrated = calibrated;
    f.armed = false;
  });
  logging_ = mounted && options_.logger_enabled;
  if (logging_) {
    logger_ = std::make_unique<StorageLogger>(*hal_.storage, options_.logger);
    logger_reported_ = false;
    commander_.Update([](SystemFlags& f) { f.logger_running = true; });
  }
  return storage_failed;
}

bool Firmware::Start() {
  start_us_ = hal_.clock->MonotonicUs();
  fsm_.Reset();
  const bool storage_failed = SysInit();
  fsm_.Transition(FsmEvent::kInitDone);

  // SYS_STARTUP: actuation (the PWM interface is active once a zero command
  // is accepted), network, then the shell in SYS_SAFE.
  const bool pwm_ok = hal_.pwm->Write(0.0, 0.0);
  commander_.Update([pwm_ok](SystemFlags& f) { f.pwm_active = pwm_ok; });
  pwm_ok_seen_ = pwm_ok;
  jitter_.ForgetWakes();
  sensing_sample_ = SensorData{};
  health_.StartFrom(commander_.flags());
  commands_.Restart(start_us_);
  telemetry_.Restart(hal_.clock->MonotonicUs());
  if (storage_failed) {
    fsm_.Transition(FsmEvent::kStorageFailed);
    Status(
        mav::kSeverityCritical,
        fmt::format("FAILSAFE: {}: SYS_FAILSAFE_STORAGE, arming refused until a restart mounts it",
                    storage_problem_));
  } else {
    fsm_.Transition(FsmEvent::kStartupDone);
    Status(mav::kSeverityInfo, options_.storage_enabled
                                   ? "ugv-firmware ready: SYS_SAFE"
                                   : "ugv-firmware ready: SYS_SAFE, no storage: not logging");
  }
  started_.store(true);
  return logging_;
}

StopReason Firmware::Finish() {
  if (logger_) {
    LoggerStep();  // what the tasks queued last
    logger_.reset();
  }
  hal_.pwm->Write(0.0, 0.0);
  commander_.Disarm();
  started_.store(false);
  return stop_reason_.load();
}

void Firmware::SuperviseStep(std::int64_t now) {
  if (options_.external_stop && options_.external_stop->load()) {
    RequestStop(StopReason::kExternal);
    return;
  }
  if (calibrator_.fit_due()) FinishCalibration();
  if (state() == FsmState::kFailsafeLink) {
    const CommandData c = data_.commands();
    if (c.last_link_us > 0 &&
        now - c.last_link_us < static_cast<std::int64_t>(options_.link_timeout_s * 1e6) &&
        fsm_.Transition(FsmEvent::kLinkRestored)) {
      Status(mav::kSeverityNotice, "link restored: SYS_SAFE, disarmed; arm to continue");
    }
  }
  if (state() == FsmState::kFailsafeSensor &&
      health_.OnlineLongerThan(now, static_cast<std::int64_t>(options_.sensor_recovery_s * 1e6)) &&
      fsm_.Transition(FsmEvent::kSensorsRecovered)) {
    Status(mav::kSeverityNotice, "sensors recovered: SYS_SAFE, disarmed");
  }
  if (commands_.RebootDue(now)) RequestStop(StopReason::kReset);
}

// --- Calibration. ---

bool Firmware::StartCalibration(Reason* reason) {
  if (commander_.armed()) {
    if (reason) *reason = "disarm first";
    return false;
  }
  if (state() != FsmState::kSafe) {
    if (reason) reason->Format("calibration only from SYS_SAFE (now {})", ToString(state()));
    return false;
  }
  if (!commander_.flags().magnetometer_online || !commander_.flags().imu_online) {
    if (reason) *reason = "magnetometer or IMU offline";
    return false;
  }
  calibrator_.Begin(hal_.clock->MonotonicUs());
  if (!fsm_.Transition(FsmEvent::kCalibrationStart)) {
    calibrator_.Cancel();
    if (reason) *reason = "state changed";
    return false;
  }
  Status(mav::kSeverityInfo, "magnetometer calibration: rotating in place");
  return true;
}

void Firmware::FinishCalibration() {
  const CalibrationOutcome r =
      calibrator_.Finish(options_.storage_enabled ? hal_.storage : nullptr);
  if (r.ok) commander_.Update([](SystemFlags& f) { f.magnetometer_calibrated = true; });
  fsm_.Transition(FsmEvent::kCalibrationDone);
  Status(r.ok ? mav::kSeverityInfo : mav::kSeverityWarning, r.message.view());
}

// --- Sensing. ---

void Firmware::SensingStep(std::int64_t now) {
  const std::int64_t period_us = PeriodUs(options_.sensing_rate_hz);
  jitter_.SensingWoke(now, period_us);
  SensorData& s = sensing_sample_;
  ReadSensors(hal_, now - start_us_, s);
  calibrator_.Correct(s);
  data_.set_sensors(s);
  // A sensor offline in an operative state: the sensor failsafe (the motors stop
  // through the state at the next actuation period).
  if (!health_.Observe(s, now, commander_)) {
    const FsmState st = state();
    if (st != FsmState::kFailsafeSensor && st != FsmState::kFailsafeStorage &&
        st != FsmState::kInit && st != FsmState::kStartup) {
      if (st == FsmState::kCalibrating) calibrator_.Cancel();
      EnterFailure(FsmEvent::kSensorFailed, SensorHealth::FailureText(s));
    }
  }
  calibrator_.Collect(s, period_us, now);
  if (logging_) {
    LogRecord rec;
    rec.kind = LogRecord::Kind::kSensor;
    rec.sensor = s;
    log_queue_.Push(rec);
  }
}

// --- Actuation and the link-loss failsafe. ---

void Firmware::ActuationStep(std::int64_t now) {
  const std::int64_t timeout_us = static_cast<std::int64_t>(options_.link_timeout_s * 1e6);
  jitter_.ActuationWoke(now);
  bool armed = commander_.armed();
  FsmState st = state();
  // A scheduled command due at this tick (the nearest one to its time) takes
  // over; outside RUN_AUTO no auto command survives to a later RUN_AUTO.
  const std::int64_t half_period = static_cast<std::int64_t>(5e5 / options_.actuation_rate_hz);
  CommandData c;
  data_.UpdateCommands([&](CommandData& d) {
    if (armed && st == FsmState::kRunAuto) {
      PromoteDueCommand(d, now + half_period);
    } else {
      d.auto_pwm_left_us = d.auto_pwm_right_us = 0.0;
      d.pending_at_us = 0;
    }
    c = d;
  });
  if (armed && IsRunning(st) && (c.last_link_us == 0 || now - c.last_link_us > timeout_us)) {
    // Link loss: stop first, then report.
    hal_.pwm->Write(0.0, 0.0);
    EnterFailure(FsmEvent::kLinkLost, "FAILSAFE: link lost, motors stopped, disarmed");
    armed = false;
    st = state();
  }
  const PwmLimits limits{options_.max_pwm_us, options_.manual_max_pwm_us,
                         options_.calibration_pwm_us};
  const PwmOutput pwm = MixPwm(c, st, armed, calibrator_.collecting(), limits);
  const bool ok = hal_.pwm->Write(pwm.left_us, pwm.right_us);
  if (ok != pwm_ok_seen_) {
    commander_.Update([ok](SystemFlags& f) { f.pwm_active = ok; });
    pwm_ok_seen_ = ok;
  }
  ActuationData a;
  a.time_us = now - start_us_;
  a.pwm_left_us = pwm.left_us;
  a.pwm_right_us = pwm.right_us;
  a.state = st;
  a.armed = armed;
  data_.set_actuation(a);
  if (logging_) {
    LogRecord rec;
    rec.kind = LogRecord::Kind::kActuation;
    rec.actuation = a;
    log_queue_.Push(rec);
  }
}

// --- Logger. ---

void Firmware::LoggerStep() {
  if (!logger_) return;
  // Small pops keep the queue's lock short for the real-time producers.
  std::size_t n;
  while ((n = log_queue_.Pop(log_batch_)) > 0) {
    if (!logger_->Write(std::span(log_batch_.data(), n)) && !logger_reported_) {
      Status(mav::kSeverityError, "logger: storage write failed");
      logger_reported_ = true;
    }
  }
}

// --- Network. ---

void Firmware::ReceiveStep(int timeout_ms) {
  link_.Receive(timeout_ms,
                [this](const mav::FrameView& f, const mav::Message& m) { commands_.Handle(f, m); });
}

TelemetrySnapshot Firmware::TelemetryNow(std::int64_t now_us) const {
  TelemetrySnapshot snap;
  snap.sensors = data_.sensors();
  snap.actuation = data_.actuation();
  snap.flags = commander_.flags();
  snap.state = state();
  snap.parser = link_.parser_stats();
  snap.uptime_us = now_us - start_us_;
  return snap;
}

std::int64_t Firmware::SendStep(std::int64_t now) {
  // Drain the outbox promptly (ACKs), then telemetry at the tick.
  for (mav::Message m; outbox_.Pop(m);) {
#if !defined(UGV_BARE_METAL)
    if (const auto* st = std::get_if<mav::Statustext>(&m)) {
      for (const auto& t : console_texts_.Add(options_.link.sysid, options_.link.compid, *st)) {
        std::fprintf(stderr, "ugv-firmware: %s\n", t.text.c_str());
      }
    }
#endif
    link_.Send(m);
  }
  if (telemetry_.due(now)) telemetry_.Tick(now, TelemetryNow(now), link_);
  return telemetry_.next_us();
}

}  // namespace ugv::firmware
