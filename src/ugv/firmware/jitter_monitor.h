#pragma once
// Timing of the real-time pair (docs/firmware.md, "Threads"; the shell's `info`):
// how far each sensing period was from its nominal length (a histogram of 10 µs
// bins, capacity.h), and the longest actuation period. Written by the sensing
// and actuation tasks, read by any task: relaxed atomics, no lock, no allocation.

#include <array>
#include <atomic>
#include <cstdint>

#include "ugv/firmware/capacity.h"

namespace ugv::firmware {

struct JitterStats {
  std::uint64_t samples = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;  ///< |actual period - nominal period|
};

class JitterMonitor {
 public:
  /// The sensing task woke at now_us (monotonic) for a period of nominal length
  /// period_us: records the deviation of the period that ended (none at the first wake).
  void SensingWoke(std::int64_t now_us, std::int64_t period_us);
  /// The actuation task woke at now_us: records the period that ended.
  void ActuationWoke(std::int64_t now_us);
  /// The next wakes start anew (no period ends at them): at start-up. The
  /// statistics stay.
  void ForgetWakes() { sensing_last_wake_us_ = actuation_last_wake_us_ = 0; }

  /// Samples, median, 99th percentile (bin upper edges) and maximum of the
  /// sensing deviations so far.
  JitterStats sensing_jitter() const;
  double actuation_max_period_us() const { return actuation_max_period_us_.load(); }
  /// Clears the statistics (both tasks).
  void Reset();

 private:
  std::array<std::atomic<std::uint32_t>, kJitterBins> bins_{};
  std::atomic<double> max_us_{0.0};
  std::atomic<double> actuation_max_period_us_{0.0};
  std::int64_t sensing_last_wake_us_ = 0;    ///< the sensing task's only
  std::int64_t actuation_last_wake_us_ = 0;  ///< the actuation task's only
};

}  // namespace ugv::firmware
