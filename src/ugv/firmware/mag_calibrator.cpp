#include "ugv/firmware/mag_calibrator.h"

#include <cmath>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <span>

#include "ugv/firmware/calibration_file.h"

namespace ugv::firmware {

bool MagCalibrator::Load(Storage& storage, std::string* refusal) {
  bool loaded = false;
  std::string text;
  if (storage.ReadFile(kCalibrationFile, &text)) {
    std::string why;
    if (auto c = CalibrationFromJson(text, &why)) {
      std::lock_guard lock(mutex_);
      calibration_ = *c;
      loaded = true;
      message_.Format("loaded {}", kCalibrationFile);
    } else {
      std::fprintf(stderr, "ugv-firmware: warning: %s (the magnetometer stays uncalibrated)\n",
                   why.c_str());
      SetMessage(why);
      if (refusal) *refusal = why;
    }
  } else {
    SetMessage("no calibration stored: run `calibration`");
  }
  valid_.store(loaded);
  return loaded;
}

void MagCalibrator::SetUncalibrated(std::string_view message) {
  SetMessage(message);
  valid_.store(false);
}

void MagCalibrator::Begin(std::int64_t now_us) {
  count_ = 0;
  turned_rad_ = 0.0;
  start_us_ = now_us;
  SetMessage("calibration running: rotating in place");
  phase_.store(kCollecting, std::memory_order_release);
}

void MagCalibrator::Collect(const SensorData& s, std::int64_t period_us, std::int64_t now_us) {
  if (phase_.load(std::memory_order_acquire) != kCollecting) return;
  // The horizontal field while the gyro integrates the turn.
  if (s.mag_ok && count_ < kMaxCalSamples) {
    samples_[count_++] = Eigen::Vector2d(s.mag.field_ut[0], s.mag.field_ut[1]);
  }
  turned_rad_ += std::abs(s.imu.gyro_rad_s[2]) * static_cast<double>(period_us) * 1e-6;
  if (turned_rad_ >= turn_rad_ || count_ == kMaxCalSamples) {
    phase_.store(kCollected, std::memory_order_release);
  } else if (now_us - start_us_ > static_cast<std::int64_t>(timeout_s_ * 1e6)) {
    phase_.store(kTimedOut, std::memory_order_release);
  }
}

CalibrationOutcome MagCalibrator::Finish(Storage* storage) {
  // No heap: the samples are fitted where sensing stored them, the message is a fixed buffer.
  const int phase = phase_.load(std::memory_order_acquire);
  const std::span<const Eigen::Vector2d> samples(samples_.data(), count_);
  CalibrationOutcome out;
  CalibrationMessage& msg = out.message;
  if (phase == kTimedOut) {
    msg.Format("calibration failed: timed out after {:.0f} s, turned {:.0f} deg", timeout_s_,
               turned_rad_ * 180 / std::numbers::pi);
  } else {
    const MagFitResult fit = FitMagCalibration(samples);
    if (!fit.ok) {
      msg.Format("calibration failed: {}", fit.message.view());
    } else if (storage && !storage->WriteFileAtomic(kCalibrationFile, CalibrationToJson(fit))) {
      msg.Format("calibration failed: cannot write {}", kCalibrationFile);
    } else {
      {
        std::lock_guard lock(mutex_);
        calibration_ = fit.calibration;
      }
      valid_.store(true);
      out.ok = true;
      msg.Format("calibration done: hard iron ({:.2f}, {:.2f}) uT, rms {:.2f} uT, {} samples",
                 fit.calibration.hard_iron_ut.x(), fit.calibration.hard_iron_ut.y(),
                 fit.rms_residual_ut, fit.samples);
      if (!storage) msg.Append(" (kept in memory: no storage)");
    }
  }
  SetMessage(msg.view());
  phase_.store(kIdle);
  return out;
}

void MagCalibrator::Correct(SensorData& s) const {
  s.mag_calibrated = valid_.load();
  if (s.mag_ok && s.mag_calibrated) {
    MagCalibration c;
    {
      std::lock_guard lock(mutex_);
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
}

std::string MagCalibrator::message() const {
  std::lock_guard lock(mutex_);
  return std::string(message_.view());
}

void MagCalibrator::SetMessage(std::string_view text) {
  std::lock_guard lock(mutex_);
  message_ = text;
}

}  // namespace ugv::firmware
