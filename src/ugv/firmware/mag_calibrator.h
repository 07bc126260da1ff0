#pragma once
// The magnetometer calibration of the firmware (docs/firmware.md, "Magnetometer
// calibration"): the calibration in use, and a calibration run. A run rotates in
// place while the sensing task collects the horizontal field and the gyro's turn
// (Collect) until the turn is complete, the buffer full or the time up; the
// supervision task then fits hard and soft iron where the samples lie (Finish,
// mag_calibration.h) and, when the fit is good, stores it and uses it at once.
// The firmware drives the tracks and the state machine around it (firmware.cpp).
//
// Threads: a run's phase is an atomic that hands the samples over (Begin by the
// requesting task, Collect by sensing, Finish by supervision: release/acquire);
// the calibration in use and the message sit behind a lock that sensing holds
// only to copy them. Nothing here allocates after start-up but message() and the
// calibration file (a storage's write).

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "ugv/core/fixed_text.h"
#include "ugv/firmware/capacity.h"
#include "ugv/firmware/global_data.h"
#include "ugv/firmware/hal.h"
#include "ugv/firmware/sync.h"
#include "ugv/navigation/mag_calibration.h"

namespace ugv::firmware {

/// The calibration's status text (a fixed buffer: no allocation).
using CalibrationMessage = FixedText<160>;

/// The end of a calibration run.
struct CalibrationOutcome {
  bool ok = false;             ///< a fit is in use (and stored, with a storage)
  CalibrationMessage message;  ///< "calibration done: ..." or "calibration failed: ..."
};

class MagCalibrator {
 public:
  /// A run ends when the gyro integrated `turn_rad`, or fails after `timeout_s`.
  MagCalibrator(double turn_rad, double timeout_s) : turn_rad_(turn_rad), timeout_s_(timeout_s) {}

  // --- Start-up (SYS_INIT). ---
  /// Loads the stored calibration (kCalibrationFile) from a mounted storage; a
  /// missing, malformed or implausible file (IsPlausible, mag_calibration.h) leaves
  /// the magnetometer uncalibrated, with the reason as the message (a refused file
  /// also on stderr and in `refusal` when given). Returns whether one is in use.
  bool Load(Storage& storage, std::string* refusal = nullptr);
  /// No storage to load from: uncalibrated, `message` says why.
  void SetUncalibrated(std::string_view message);

  // --- A calibration run. ---
  /// Starts collecting at now_us (monotonic); sensing collects from its next period.
  void Begin(std::int64_t now_us);
  /// Abandons the run (a sensor failed, the state machine refused it).
  void Cancel() { phase_.store(kIdle); }
  /// Whether a run is collecting samples (the firmware turns in place meanwhile).
  bool collecting() const { return phase_.load() == kCollecting; }
  /// One sensing period of length period_us at now_us: collects the horizontal
  /// field of `s` (when the magnetometer read) and integrates the gyro's yaw rate;
  /// ends the collection when the turn is complete or the buffer full, or at the
  /// timeout. Nothing while no run collects. The sensing task's only.
  void Collect(const SensorData& s, std::int64_t period_us, std::int64_t now_us);
  /// Whether a collection ended and waits for Finish.
  bool fit_due() const {
    const int phase = phase_.load(std::memory_order_acquire);
    return phase == kCollected || phase == kTimedOut;
  }
  /// Ends the run (fit_due): fits the samples, or reports the timeout. A good fit is
  /// written to `storage` when given (nullptr: kept in memory only) and used at once;
  /// a storage that refuses the file fails the run. The message is kept (message()).
  CalibrationOutcome Finish(Storage* storage);

  // --- The calibration in use. ---
  bool calibrated() const { return valid_.load(); }
  /// Sets the calibrated fields of `s` (flag, corrected horizontal field, heading)
  /// from its raw field: zeros and a NaN heading while uncalibrated or the
  /// magnetometer offline. Allocates nothing.
  void Correct(SensorData& s) const;
  /// The last status text (loaded, running, done, failed).
  std::string message() const;

 private:
  enum Phase : int { kIdle, kCollecting, kCollected, kTimedOut };
  void SetMessage(std::string_view text);

  const double turn_rad_, timeout_s_;
  // The run: written by Begin before the phase's release, then by sensing only
  // (Collect) until it releases kCollected/kTimedOut to Finish.
  std::array<Eigen::Vector2d, kMaxCalSamples> samples_{};
  std::size_t count_ = 0;
  double turned_rad_ = 0.0;
  std::int64_t start_us_ = 0;
  std::atomic<int> phase_{kIdle};

  mutable Mutex mutex_;
  MagCalibration calibration_;  ///< guarded by mutex_
  CalibrationMessage message_;  ///< guarded by mutex_
  std::atomic<bool> valid_{false};
};

}  // namespace ugv::firmware
