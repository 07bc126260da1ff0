#include "ugv/firmware/firmware.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/firmware/shell.h"

namespace ugv::firmware {

namespace mav = ugv::mavlink;

// --- Calibration file. ---

std::string CalibrationToJson(const MagFitResult& fit) {
  const MagCalibration& c = fit.calibration;
  nlohmann::json j;
  j["hard_iron_ut"] = {c.hard_iron_ut.x(), c.hard_iron_ut.y()};
  j["soft_iron_correction"] = {c.soft_iron_correction(0, 0), c.soft_iron_correction(0, 1),
                               c.soft_iron_correction(1, 0), c.soft_iron_correction(1, 1)};
  j["field_ut"] = c.field_ut;
  j["rms_residual_ut"] = fit.rms_residual_ut;
  j["coverage_deg"] = fit.coverage_rad * 180.0 / std::numbers::pi;
  j["samples"] = fit.samples;
  return j.dump(2) + "\n";
}

std::optional<MagCalibration> CalibrationFromJson(std::string_view text, std::string* reason) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  auto fail = [&](const std::string& why) -> std::optional<MagCalibration> {
    if (reason) *reason = fmt::format("{}: {}", kCalibrationFile, why);
    return std::nullopt;
  };
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  auto numbers = [&](const char* key, std::size_t n, double* out) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) return false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!j[key][i].is_number()) return false;
      out[i] = j[key][i].get<double>();
      if (!std::isfinite(out[i])) return false;
    }
    return true;
  };
  double h[2], w[4], r[1];
  if (!numbers("hard_iron_ut", 2, h)) return fail("field 'hard_iron_ut' must be 2 finite numbers");
  if (!numbers("soft_iron_correction", 4, w)) {
    return fail("field 'soft_iron_correction' must be 4 finite numbers");
  }
  if (!j.contains("field_ut") || !j["field_ut"].is_number()) return fail("field 'field_ut' missing");
  r[0] = j["field_ut"].get<double>();
  MagCalibration c;
  c.hard_iron_ut = {h[0], h[1]};
  c.soft_iron_correction << w[0], w[1], w[2], w[3];
  c.field_ut = r[0];
  if (!(std::abs(c.soft_iron_correction.determinant()) > 1e-6)) {
    return fail("field 'soft_iron_correction' is singular");
  }
  return c;
}

// --- Construction, threads. ---

Firmware::Firmware(const Hal& hal, FirmwareOptions options)
    : hal_(hal), options_(std::move(options)), link_(options_.link) {
  UGV_DEMAND(hal_.clock && hal_.pwm && hal_.encoders && hal_.imu && hal_.magnetometer &&
             hal_.storage && hal_.socket && hal_.platform);
}

void Firmware::RequestStop(StopReason reason) {
  StopReason expected = StopReason::kNone;
  stop_reason_.compare_exchange_strong(expected, reason);
  stop_.store(true);
  outbox_signal_.Notify();
}

std::int64_t Firmware::uptime_us() const { return hal_.clock->MonotonicUs() - start_us_; }

bool Firmware::Transition(FsmEvent event) {
  std::lock_guard lock(fsm_mutex_);
  const std::optional<FsmState> next = NextState(state_.load(), event);
  if (!next) return false;
  state_.store(*next);
  return true;
}

bool Firmware::Request(FsmEvent event, Reason* reason) {
  const FsmState from = state();
  if (!Transition(event)) {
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
  if (!r.ok && r.reason == kArmRefusalStorage && !storage_problem_.empty()) r.reason = storage_problem_;
  return r;
}
void Firmware::Disarm() { commander_.Disarm(); }

void Firmware::EnterFailure(FsmEvent event, std::string_view text) {
  if (!Transition(event)) return;
  commander_.Disarm();
  Status(mav::kSeverityCritical, text);
}

void Firmware::Status(std::uint8_t severity, std::string_view text) {
  std::array<mav::Statustext, kMaxStatusChunks> chunks;
  std::uint16_t id = 0;
  if (text.size() > mav::kStatustextChunkChars) {
    // A new non-zero id per chunked text (0 means "not chunked").
    do {
      id = static_cast<std::uint16_t>(status_id_.fetch_add(1) + 1);
    } while (id == 0);
  }
  const std::size_t n = mav::SplitStatustext(severity, text, id, chunks);
  {
    // One lock for all chunks: texts from different threads do not interleave.
    std::lock_guard lock(outbox_mutex_);
    for (std::size_t i = 0; i < n; ++i) PushOutboxLocked(chunks[i]);
  }
  outbox_signal_.Notify();
}

void Firmware::PushOutboxLocked(const mav::Message& m) {
  // Full (a flood of commands): drop the oldest, the newest answer matters most.
  if (outbox_count_ == kOutboxCapacity) {
    outbox_head_ = (outbox_head_ + 1) % kOutboxCapacity;
    --outbox_count_;
  }
  outbox_[(outbox_head_ + outbox_count_) % kOutboxCapacity] = m;
  ++outbox_count_;
}

void Firmware::Queue(const mav::Message& m) {
  {
    std::lock_guard lock(outbox_mutex_);
    PushOutboxLocked(m);
  }
  outbox_signal_.Notify();
}

// --- Start: SYS_INIT, SYS_STARTUP; Finish; supervision. ---

std::array<TaskSpec, kTaskCount> Firmware::tasks() const {
  auto period = [](double hz) { return static_cast<std::int64_t>(1e6 / hz); };
  return {{{"sensing", period(options_.sensing_rate_hz), 80},
           {"actuation", period(options_.actuation_rate_hz), 79},
           {"net_rx", 0, 0},
           {"net_tx", period(options_.telemetry_rate_hz), 0},
           {"logger", 50000, 0},
           {"supervise", 20000, 0}}};
}

bool Firmware::Start() {
  start_us_ = hal_.clock->MonotonicUs();
  state_.store(FsmState::kInit);
  // SYS_INIT: storage, sensors, calibration, commander, logger. A storage that
  // cannot be mounted is a failure (reported once the link is up, below).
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
  if (mounted) {
    std::string text;
    if (hal_.storage->ReadFile(kCalibrationFile, &text)) {
      std::string why;
      if (auto c = CalibrationFromJson(text, &why)) {
        std::lock_guard lock(cal_mutex_);
        calibration_ = *c;
        calibrated = true;
        cal_message_.Format("loaded {}", kCalibrationFile);
      } else {
        std::fprintf(stderr, "ugv-firmware: ignoring calibration: %s\n", why.c_str());
        cal_message_ = why;
      }
    } else {
      cal_message_ = "no calibration stored: run `calibration`";
    }
  } else if (!options_.storage_enabled) {
    cal_message_ = "no storage: run `calibration` (the result is kept in memory only)";
  } else {
    cal_message_.Format("no calibration: {}", storage_problem_);
  }
  calibration_valid_.store(calibrated);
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
  Transition(FsmEvent::kInitDone);

  // SYS_STARTUP: actuation (the PWM interface is active once a zero command
  // is accepted), network, then the shell in SYS_SAFE.
  const bool pwm_ok = hal_.pwm->Write(0.0, 0.0);
  commander_.Update([pwm_ok](SystemFlags& f) { f.pwm_active = pwm_ok; });
  pwm_ok_seen_ = pwm_ok;
  sensing_last_wake_us_ = actuation_last_wake_us_ = 0;
  sensing_sample_ = SensorData{};
  sensing_seen_ = commander_.flags();
  telemetry_next_us_ = hal_.clock->MonotonicUs();
  telemetry_tick_ = 0;
  if (storage_failed) {
    Transition(FsmEvent::kStorageFailed);
    Status(mav::kSeverityCritical,
           fmt::format("FAILSAFE: {}: SYS_FAILSAFE_STORAGE, arming refused until a restart mounts it",
                       storage_problem_));
  } else {
    Transition(FsmEvent::kStartupDone);
    Status(mav::kSeverityInfo, options_.storage_enabled ? "ugv-firmware ready: SYS_SAFE"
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
  {
    if (options_.external_stop && options_.external_stop->load()) {
      RequestStop(StopReason::kExternal);
      return;
    }
    const int phase = cal_phase_.load(std::memory_order_acquire);
    if (phase == kCalCollected || phase == kCalTimedOut) FinishCalibration();
    if (state() == FsmState::kFailsafeLink) {
      const CommandData c = data_.commands();
      if (c.last_link_us > 0 && now - c.last_link_us < static_cast<std::int64_t>(options_.link_timeout_s * 1e6) &&
          Transition(FsmEvent::kLinkRestored)) {
        Status(mav::kSeverityNotice, "link restored: SYS_SAFE, disarmed; arm to continue");
      }
    }
    if (state() == FsmState::kFailsafeSensor && sensors_ok_since_us_ > 0 &&
        now - sensors_ok_since_us_ > static_cast<std::int64_t>(options_.sensor_recovery_s * 1e6) &&
        Transition(FsmEvent::kSensorsRecovered)) {
      Status(mav::kSeverityNotice, "sensors recovered: SYS_SAFE, disarmed");
    }
    const std::int64_t reboot = reboot_at_us_.load();
    if (reboot > 0 && now >= reboot) {
      reboot_at_us_.store(0);
      RequestStop(StopReason::kReset);
    }
  }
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
  cal_count_ = 0;
  cal_turned_rad_ = 0.0;
  cal_start_us_ = hal_.clock->MonotonicUs();
  {
    std::lock_guard lock(cal_mutex_);
    cal_message_ = "calibration running: rotating in place";
  }
  cal_phase_.store(kCalCollecting, std::memory_order_release);
  if (!Transition(FsmEvent::kCalibrationStart)) {
    cal_phase_.store(kCalIdle);
    if (reason) *reason = "state changed";
    return false;
  }
  Status(mav::kSeverityInfo, "magnetometer calibration: rotating in place");
  return true;
}

std::string Firmware::last_calibration_message() const {
  std::lock_guard lock(cal_mutex_);
  return std::string(cal_message_.view());
}

void Firmware::FinishCalibration() {
  // No heap: the samples are fitted where sensing stored them, the message is a fixed buffer.
  const int phase = cal_phase_.load(std::memory_order_acquire);
  const std::span<const Eigen::Vector2d> samples(cal_samples_.data(), cal_count_);
  FixedText<160> msg;
  if (phase == kCalTimedOut) {
    msg.Format("calibration failed: timed out after {:.0f} s, turned {:.0f} deg", options_.calibration_timeout_s,
               cal_turned_rad_ * 180 / std::numbers::pi);
  } else {
    const MagFitResult fit = FitMagCalibration(samples);
    if (!fit.ok) {
      msg.Format("calibration failed: {}", fit.message.view());
    } else if (options_.storage_enabled && !hal_.storage->WriteFileAtomic(kCalibrationFile, CalibrationToJson(fit))) {
      msg.Format("calibration failed: cannot write {}", kCalibrationFile);
    } else {
      {
        std::lock_guard lock(cal_mutex_);
        calibration_ = fit.calibration;
      }
      calibration_valid_.store(true);
      commander_.Update([](SystemFlags& f) { f.magnetometer_calibrated = true; });
      msg.Format("calibration done: hard iron ({:.2f}, {:.2f}) uT, rms {:.2f} uT, {} samples",
                 fit.calibration.hard_iron_ut.x(), fit.calibration.hard_iron_ut.y(), fit.rms_residual_ut, fit.samples);
      if (!options_.storage_enabled) msg.Append(" (kept in memory: no storage)");
    }
  }
  {
    std::lock_guard lock(cal_mutex_);
    cal_message_ = msg.view();
  }
  cal_phase_.store(kCalIdle);
  Transition(FsmEvent::kCalibrationDone);
  Status(msg.find("failed") == std::string_view::npos ? mav::kSeverityInfo : mav::kSeverityWarning, msg.view());
}

// --- Sensing. ---

JitterStats Firmware::sensing_jitter() const {
  JitterStats s;
  std::uint64_t total = 0;
  for (const auto& b : jitter_bins_) total += b.load(std::memory_order_relaxed);
  s.samples = total;
  s.max_us = jitter_max_us_.load();
  if (total == 0) return s;
  std::uint64_t acc = 0;
  bool have50 = false;
  for (std::size_t i = 0; i < kJitterBins; ++i) {
    acc += jitter_bins_[i].load(std::memory_order_relaxed);
    if (!have50 && acc * 2 >= total) {
      s.p50_us = static_cast<double>(i + 1) * 10.0;
      have50 = true;
    }
    if (acc * 100 >= total * 99) {
      s.p99_us = static_cast<double>(i + 1) * 10.0;
      break;
    }
  }
  return s;
}

void Firmware::ResetJitterStats() {
  for (auto& b : jitter_bins_) b.store(0, std::memory_order_relaxed);
  jitter_max_us_.store(0.0);
  actuation_max_period_us_.store(0.0);
}

void Firmware::SensingStep(std::int64_t now) {
  const std::int64_t period_us = static_cast<std::int64_t>(1e6 / options_.sensing_rate_hz);
  std::int64_t& last_wake = sensing_last_wake_us_;
  SensorData& s = sensing_sample_;
  SystemFlags& seen = sensing_seen_;
  {
    if (last_wake > 0) {
      const double dev = std::abs(static_cast<double>(now - last_wake - period_us));
      const std::size_t bin = std::min(kJitterBins - 1, static_cast<std::size_t>(dev / 10.0));
      jitter_bins_[bin].fetch_add(1, std::memory_order_relaxed);
      if (dev > jitter_max_us_.load(std::memory_order_relaxed)) jitter_max_us_.store(dev);
    }
    last_wake = now;

    s.time_us = now - start_us_;
    ++s.seq;
    s.encoders_ok = hal_.encoders->Read(s.encoders) && std::isfinite(s.encoders.left_rad_s) &&
                    std::isfinite(s.encoders.right_rad_s);
    s.imu_ok = hal_.imu->Read(s.imu);
    for (int i = 0; i < 3; ++i) {
      s.imu_ok = s.imu_ok && std::isfinite(s.imu.gyro_rad_s[i]) && std::isfinite(s.imu.accel_m_s2[i]);
    }
    s.mag_ok = hal_.magnetometer->Read(s.mag);
    for (int i = 0; i < 3; ++i) s.mag_ok = s.mag_ok && std::isfinite(s.mag.field_ut[i]);
    s.mag_calibrated = calibration_valid_.load();
    if (s.mag_ok && s.mag_calibrated) {
      MagCalibration c;
      {
        std::lock_guard lock(cal_mutex_);
        c = calibration_;
      }
      const Eigen::Vector2d m = c.Apply({s.mag.field_ut[0], s.mag.field_ut[1]});
      s.mag_cal_x_ut = m.x();
      s.mag_cal_y_ut = m.y();
      s.mag_heading_rad = std::atan2(-m.y(), m.x());
    } else {
      s.mag_cal_x_ut = s.mag_cal_y_ut = 0.0;
      s.mag_heading_rad = NAN;
    }
    s.truth_valid = hal_.truth != nullptr && hal_.truth->Read(s.truth);
    data_.set_sensors(s);

    // Sensor health: the commander's flags change only on a change of status.
    if (s.encoders_ok != seen.encoders_online || s.imu_ok != seen.imu_online ||
        s.mag_ok != seen.magnetometer_online) {
      commander_.Update([&](SystemFlags& f) {
        f.encoders_online = s.encoders_ok;
        f.imu_online = s.imu_ok;
        f.magnetometer_online = s.mag_ok;
      });
      seen.encoders_online = s.encoders_ok;
      seen.imu_online = s.imu_ok;
      seen.magnetometer_online = s.mag_ok;
    }
    const bool all_ok = s.encoders_ok && s.imu_ok && s.mag_ok;
    if (!all_ok) {
      sensors_ok_since_us_ = 0;
      const FsmState st = state();
      if (st != FsmState::kFailsafeSensor && st != FsmState::kFailsafeStorage && st != FsmState::kInit &&
          st != FsmState::kStartup) {
        const char* which = !s.encoders_ok ? "FAILSAFE: encoders offline, motors stopped, disarmed"
                            : !s.imu_ok    ? "FAILSAFE: IMU offline, motors stopped, disarmed"
                                           : "FAILSAFE: magnetometer offline, motors stopped, disarmed";
        if (st == FsmState::kCalibrating) cal_phase_.store(kCalIdle);
        EnterFailure(FsmEvent::kSensorFailed, which);
      }
    } else if (sensors_ok_since_us_ == 0) {
      sensors_ok_since_us_ = now;
    }

    // Calibration: collect the horizontal field while the gyro integrates the turn.
    if (cal_phase_.load(std::memory_order_acquire) == kCalCollecting) {
      if (s.mag_ok && cal_count_ < kMaxCalSamples) {
        cal_samples_[cal_count_++] = Eigen::Vector2d(s.mag.field_ut[0], s.mag.field_ut[1]);
      }
      cal_turned_rad_ += std::abs(s.imu.gyro_rad_s[2]) * static_cast<double>(period_us) * 1e-6;
      if (cal_turned_rad_ >= options_.calibration_turn_rad || cal_count_ == kMaxCalSamples) {
        cal_phase_.store(kCalCollected, std::memory_order_release);
      } else if (now - cal_start_us_ > static_cast<std::int64_t>(options_.calibration_timeout_s * 1e6)) {
        cal_phase_.store(kCalTimedOut, std::memory_order_release);
      }
    }

    LogRecord rec;
    rec.kind = LogRecord::Kind::kSensor;
    rec.sensor = s;
    if (logging_) log_queue_.Push(rec);
  }
}

// --- Actuation and the link-loss failsafe. ---

namespace {

// A pending scheduled command due by `now` (monotonic) becomes the auto command.
void PromoteDueCommand(CommandData& c, std::int64_t now) {
  if (c.pending_at_us == 0 || now < c.pending_at_us) return;
  c.auto_pwm_left_us = c.pending_pwm_left_us;
  c.auto_pwm_right_us = c.pending_pwm_right_us;
  c.auto_time_us = now;
  c.pending_at_us = 0;
}

}  // namespace

void Firmware::ActuationStep(std::int64_t now) {
  const std::int64_t timeout_us = static_cast<std::int64_t>(options_.link_timeout_s * 1e6);
  std::int64_t& last_wake = actuation_last_wake_us_;
  bool& pwm_ok_seen = pwm_ok_seen_;
  ActuationData a;
  {
    if (last_wake > 0) {
      const double p = static_cast<double>(now - last_wake);
      if (p > actuation_max_period_us_.load(std::memory_order_relaxed)) actuation_max_period_us_.store(p);
    }
    last_wake = now;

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
    double left = 0.0, right = 0.0;
    if (armed && st == FsmState::kRunAuto) {
      left = c.auto_pwm_left_us;
      right = c.auto_pwm_right_us;
    } else if (armed && st == FsmState::kRunManual) {
      double f = c.manual_forward, t = c.manual_yaw;
      const double norm = std::abs(f) + std::abs(t);
      if (norm > 1.0) {
        f /= norm;
        t /= norm;
      }
      left = options_.manual_max_pwm_us * (f + t);
      right = options_.manual_max_pwm_us * (f - t);
    } else if (st == FsmState::kCalibrating && cal_phase_.load() == kCalCollecting) {
      // Rotate in place, counter-clockwise.
      left = -options_.calibration_pwm_us;
      right = options_.calibration_pwm_us;
    }
    if (!std::isfinite(left) || !std::isfinite(right)) left = right = 0.0;
    left = std::clamp(left, -options_.max_pwm_us, options_.max_pwm_us);
    right = std::clamp(right, -options_.max_pwm_us, options_.max_pwm_us);
    const bool ok = hal_.pwm->Write(left, right);
    if (ok != pwm_ok_seen) {
      commander_.Update([ok](SystemFlags& f) { f.pwm_active = ok; });
      pwm_ok_seen = ok;
    }
    a.time_us = now - start_us_;
    a.pwm_left_us = left;
    a.pwm_right_us = right;
    a.state = st;
    a.armed = armed;
    data_.set_actuation(a);
    LogRecord rec;
    rec.kind = LogRecord::Kind::kActuation;
    rec.actuation = a;
    if (logging_) log_queue_.Push(rec);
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

mav::LinkStats Firmware::link_stats() const {
  std::lock_guard lock(link_stats_mutex_);
  return link_stats_snapshot_;
}
mav::ParserStats Firmware::parser_stats() const {
  std::lock_guard lock(link_stats_mutex_);
  return parser_stats_snapshot_;
}

void Firmware::ReceiveStep(int timeout_ms) {
  std::array<std::uint8_t, 512> buf{};
  {
    const long n = hal_.socket->Receive(buf, timeout_ms);
    if (n <= 0) return;
    const std::uint64_t now_ts = mav::SigningTimestampFromUnixUs(hal_.clock->UnixUs());
    link_.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), now_ts,
                  [this](const mav::FrameView& f, const mav::Message& m) { HandleMessage(f, m); });
    std::lock_guard lock(link_stats_mutex_);
    link_stats_snapshot_ = link_.stats();
    parser_stats_snapshot_ = link_.parser_stats();
  }
}

void Firmware::HandleMessage(const mav::FrameView& f, const mav::Message& m) {
  const std::uint8_t me = options_.link.sysid;
  if (f.sysid == me) return;  // our own frames echoed back
  const std::int64_t now = hal_.clock->MonotonicUs();
  auto for_us = [me](std::uint8_t target) { return target == 0 || target == me; };
  if (std::holds_alternative<mav::Heartbeat>(m)) {
    data_.UpdateCommands([now](CommandData& c) { c.last_link_us = now; });
  } else if (const auto* cmd = std::get_if<mav::CommandLong>(&m)) {
    if (!for_us(cmd->target_system)) return;
    data_.UpdateCommands([now](CommandData& c) { c.last_link_us = now; });
    HandleCommand(f, *cmd);
  } else if (const auto* mc = std::get_if<mav::ManualControl>(&m)) {
    if (!for_us(mc->target)) return;
    data_.UpdateCommands([&](CommandData& c) {
      c.manual_forward = std::clamp(mc->x / 1000.0, -1.0, 1.0);
      c.manual_yaw = std::clamp(mc->r / 1000.0, -1.0, 1.0);
      c.manual_time_us = now;
      c.last_link_us = now;
    });
  } else if (const auto* act = std::get_if<mav::SetActuatorControlTarget>(&m)) {
    if (!for_us(act->target_system) || act->group_mlx != 0) return;
    const double l = static_cast<double>(act->controls[0]) * 20000.0;
    const double r = static_cast<double>(act->controls[1]) * 20000.0;
    if (!std::isfinite(l) || !std::isfinite(r)) return;  // a bad command is not a valid command
    const double left = std::clamp(std::round(l), -options_.max_pwm_us, options_.max_pwm_us);
    const double right = std::clamp(std::round(r), -options_.max_pwm_us, options_.max_pwm_us);
    // Stamped ahead of the uptime (and not too far): held for its time.
    const std::int64_t uptime = now - start_us_;
    const bool later = act->time_usec > static_cast<std::uint64_t>(std::max<std::int64_t>(0, uptime)) &&
                       act->time_usec <= static_cast<std::uint64_t>(uptime + kMaxScheduleAheadUs);
    data_.UpdateCommands([&](CommandData& c) {
      c.last_link_us = now;
      if (later) {
        PromoteDueCommand(c, now);  // a pending one whose time has come is not lost
        c.pending_pwm_left_us = left;
        c.pending_pwm_right_us = right;
        c.pending_at_us = start_us_ + static_cast<std::int64_t>(act->time_usec);
      } else {
        c.auto_pwm_left_us = left;
        c.auto_pwm_right_us = right;
        c.auto_time_us = now;
        c.pending_at_us = 0;
      }
    });
  }
}

namespace {

// A COMMAND_LONG parameter that must hold a whole number in [0, 2^24] (MAVLink
// sends mode numbers and flags as floats): false for a negative, fractional,
// huge or non-finite value, which a cast would turn into undefined behaviour.
bool WholeParam(float p, std::uint32_t* out) {
  if (!(p >= 0.0f && p <= 16777216.0f) || p != std::floor(p)) return false;
  *out = static_cast<std::uint32_t>(p);
  return true;
}

}  // namespace

void Firmware::HandleCommand(const mav::FrameView& f, const mav::CommandLong& c) {
  mav::CommandAck ack;
  ack.command = c.command;
  ack.target_system = f.sysid;
  ack.target_component = f.compid;
  FixedText<160> text;  // the refusal's STATUSTEXT, without heap
  auto deny = [&](std::string_view why) {
    ack.result = mav::kResultDenied;
    Queue(ack);
    Status(mav::kSeverityWarning, why);
  };
  switch (c.command) {
    case mav::kCmdComponentArmDisarm: {
      if (c.param[0] >= 0.5f) {
        const ArmResult r = Arm();
        if (!r.ok) return deny(text.Format("arming refused: {}", r.reason));
        ack.result = mav::kResultAccepted;
        Queue(ack);
        Status(mav::kSeverityInfo, "armed");
      } else {
        Disarm();
        ack.result = mav::kResultAccepted;
        Queue(ack);
      }
      return;
    }
    case mav::kCmdDoSetMode: {
      std::uint32_t base = 0, custom = 0;
      if (!WholeParam(c.param[0], &base) || !WholeParam(c.param[1], &custom))
        return deny(text.Format("mode change refused: base mode {} / custom mode {} are not whole numbers >= 0",
                                c.param[0], c.param[1]));
      FsmEvent e = FsmEvent::kSelectSafe;
      if (base & mav::kModeFlagCustomModeEnabled) {
        if (custom == static_cast<std::uint32_t>(FsmState::kRunAuto)) e = FsmEvent::kSelectAuto;
        else if (custom == static_cast<std::uint32_t>(FsmState::kRunManual)) e = FsmEvent::kSelectManual;
        else if (custom != static_cast<std::uint32_t>(FsmState::kSafe)) {
          return deny(text.Format("mode {} is not selectable (2 safe, 3 auto, 4 manual)", custom));
        }
      } else if (base & mav::kModeFlagAutoEnabled) {
        e = FsmEvent::kSelectAuto;
      } else if (base & mav::kModeFlagManualInputEnabled) {
        e = FsmEvent::kSelectManual;
      }
      Reason why;
      if (!Request(e, &why)) return deny(text.Format("mode change refused: {}", why.view()));
      ack.result = mav::kResultAccepted;
      Queue(ack);
      return;
    }
    case mav::kCmdPreflightCalibration: {
      if (c.param[1] < 0.5f) {  // param2 = magnetometer; nothing else can be calibrated
        ack.result = mav::kResultUnsupported;
        Queue(ack);
        return;
      }
      Reason why;
      if (!StartCalibration(&why)) return deny(text.Format("calibration refused: {}", why.view()));
      ack.result = mav::kResultAccepted;
      Queue(ack);
      return;
    }
    case mav::kCmdPreflightRebootShutdown: {
      std::uint32_t what = 0;
      if (!WholeParam(c.param[0], &what) || what != 1) {
        ack.result = mav::kResultUnsupported;
        Queue(ack);
        return;
      }
      if (commander_.armed()) return deny("reboot refused: disarm first");
      ack.result = mav::kResultAccepted;
      Queue(ack);
      Status(mav::kSeverityNotice, "rebooting");
      reboot_at_us_.store(hal_.clock->MonotonicUs() + 200000);  // let the ACK go out first
      return;
    }
    default:
      ack.result = mav::kResultUnsupported;
      Queue(ack);
      return;
  }
}

void Firmware::SendFrame(const mav::Message& m) {
  std::array<std::uint8_t, mav::kMaxFrameLen> buf{};
  const std::size_t n = link_.Pack(m, mav::SigningTimestampFromUnixUs(hal_.clock->UnixUs()), buf);
  hal_.socket->Send(std::span<const std::uint8_t>(buf.data(), n));
}

void Firmware::SendTelemetry(std::int64_t now_us, int tick) {
  const SensorData s = data_.sensors();
  const ActuationData a = data_.actuation();
  const SystemFlags fl = commander_.flags();
  const auto t_us = static_cast<std::uint64_t>(std::max<std::int64_t>(0, now_us - start_us_));
  const int per_second = std::max(1, static_cast<int>(std::lround(options_.telemetry_rate_hz)));
  if (tick % per_second == 0) {
    mav::Heartbeat hb;
    const FsmState st = state();
    hb.custom_mode = static_cast<std::uint32_t>(st);
    hb.base_mode = mav::kModeFlagCustomModeEnabled | (fl.armed ? mav::kModeFlagSafetyArmed : 0) |
                   (st == FsmState::kRunAuto ? mav::kModeFlagAutoEnabled : 0) |
                   (st == FsmState::kRunManual ? mav::kModeFlagManualInputEnabled : 0);
    hb.system_status = IsFailure(st)               ? mav::kMavStateCritical
                       : IsRunning(st)             ? mav::kMavStateActive
                       : st == FsmState::kCalibrating ? mav::kMavStateCalibrating
                       : st == FsmState::kSafe     ? mav::kMavStateStandby
                                                   : mav::kMavStateBoot;
    SendFrame(hb);
    mav::SysStatus ss;
    const std::uint32_t present = mav::kSensor3dGyro | mav::kSensor3dAccel | mav::kSensor3dMag |
                                  mav::kSensorMotorOutputs | mav::kSensorPropulsion |
                                  mav::kSensorLogging | mav::kSensorPrearmCheck;
    ss.sensors_present = present;
    ss.sensors_enabled = present;
    ss.sensors_health = (fl.imu_online ? mav::kSensor3dGyro | mav::kSensor3dAccel : std::uint32_t{0}) |
                        (fl.magnetometer_online && fl.magnetometer_calibrated ? mav::kSensor3dMag : std::uint32_t{0}) |
                        (fl.pwm_active ? mav::kSensorMotorOutputs : std::uint32_t{0}) |
                        (fl.encoders_online ? mav::kSensorPropulsion : std::uint32_t{0}) |
                        (fl.logger_running ? mav::kSensorLogging : std::uint32_t{0}) |
                        (Commander::CheckArming(fl, st).ok ? mav::kSensorPrearmCheck : std::uint32_t{0});
    const mav::ParserStats ps = parser_stats();
    ss.errors_comm = static_cast<std::uint16_t>(std::min<std::uint64_t>(ps.bad_checksum, 65535));
    SendFrame(ss);
  }
  if (s.seq == 0) return;  // no sensor sample yet: nothing true to report
  // The samples carry the time the sensing task took them.
  const auto sample_us = static_cast<std::uint64_t>(std::max<std::int64_t>(0, s.time_us));
  mav::HighresImu imu;
  imu.time_usec = sample_us;
  for (int i = 0; i < 3; ++i) {
    imu.acc_m_s2[static_cast<std::size_t>(i)] = static_cast<float>(s.imu.accel_m_s2[i]);
    imu.gyro_rad_s[static_cast<std::size_t>(i)] = static_cast<float>(s.imu.gyro_rad_s[i]);
    imu.mag_gauss[static_cast<std::size_t>(i)] = static_cast<float>(s.mag.field_ut[i] * 0.01);
  }
  imu.fields_updated = 0x1FF;  // acc, gyro, mag (bits 0-8)
  SendFrame(imu);
  mav::WheelDistance wd;
  wd.time_usec = sample_us;
  wd.count = 2;
  const double cpr = s.encoders.counts_per_rev > 0 ? s.encoders.counts_per_rev : 1.0;
  wd.distance_m[0] = static_cast<double>(s.encoders.left_counts) * 2 * std::numbers::pi / cpr * options_.wheel_radius_m;
  wd.distance_m[1] = static_cast<double>(s.encoders.right_counts) * 2 * std::numbers::pi / cpr * options_.wheel_radius_m;
  SendFrame(wd);
  mav::UgvMagHeading mh;
  mh.time_usec = sample_us;
  mh.calibrated = s.mag_calibrated ? 1 : 0;
  mh.heading_rad = static_cast<float>(s.mag_heading_rad);
  mh.mag_x_ut = static_cast<float>(s.mag_cal_x_ut);
  mh.mag_y_ut = static_cast<float>(s.mag_cal_y_ut);
  SendFrame(mh);
  if (s.truth_valid) {
    mav::UgvTruth t;
    t.time_usec = sample_us;
    t.x_m = static_cast<float>(s.truth.x_m);
    t.y_m = static_cast<float>(s.truth.y_m);
    t.psi_rad = static_cast<float>(s.truth.psi_rad);
    t.v_m_s = static_cast<float>(s.truth.v_m_s);
    t.omega_rad_s = static_cast<float>(s.truth.omega_rad_s);
    t.omega_left_rad_s = static_cast<float>(s.truth.omega_left_rad_s);
    t.omega_right_rad_s = static_cast<float>(s.truth.omega_right_rad_s);
    SendFrame(t);
  }
  if (tick % std::max(1, per_second / 10) == 0) {
    mav::ServoOutputRaw so;
    so.time_usec = static_cast<std::uint32_t>(t_us & 0xFFFFFFFFu);
    // Offset binary: the signed PWM (-20000..20000 µs) fits the unsigned field exactly.
    so.servo_raw[0] = static_cast<std::uint16_t>(std::lround(a.pwm_left_us + 20000.0));
    so.servo_raw[1] = static_cast<std::uint16_t>(std::lround(a.pwm_right_us + 20000.0));
    SendFrame(so);
  }
}

std::int64_t Firmware::SendStep(std::int64_t now) {
  const std::int64_t period_us = static_cast<std::int64_t>(1e6 / options_.telemetry_rate_hz);
  // Drain the outbox promptly (ACKs), then telemetry at the tick.
  for (;;) {
    mav::Message m;
    {
      std::lock_guard lock(outbox_mutex_);
      if (outbox_count_ == 0) break;
      m = outbox_[outbox_head_];
      outbox_head_ = (outbox_head_ + 1) % kOutboxCapacity;
      --outbox_count_;
    }
#if !defined(UGV_BARE_METAL)
    if (const auto* st = std::get_if<mav::Statustext>(&m)) {
      for (const auto& t : console_texts_.Add(options_.link.sysid, options_.link.compid, *st)) {
        std::fprintf(stderr, "ugv-firmware: %s\n", t.text.c_str());
      }
    }
#endif
    SendFrame(m);
  }
  std::int64_t& next = telemetry_next_us_;
  if (now >= next) {
    SendTelemetry(now, telemetry_tick_++);
    next += period_us;
    if (now - next > 10 * period_us) next = now + period_us;
  }
  return next;
}

}  // namespace ugv::firmware
