#include "ugv/firmware/jitter_monitor.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace ugv::firmware {

void JitterMonitor::SensingWoke(std::int64_t now_us, std::int64_t period_us) {
  if (sensing_last_wake_us_ > 0) {
    const double dev = std::abs(static_cast<double>(now_us - sensing_last_wake_us_ - period_us));
    const std::size_t bin = std::min(kJitterBins - 1, static_cast<std::size_t>(dev / 10.0));
    bins_[bin].fetch_add(1, std::memory_order_relaxed);
    if (dev > max_us_.load(std::memory_order_relaxed)) max_us_.store(dev);
  }
  sensing_last_wake_us_ = now_us;
}

void JitterMonitor::ActuationWoke(std::int64_t now_us) {
  if (actuation_last_wake_us_ > 0) {
    const double p = static_cast<double>(now_us - actuation_last_wake_us_);
    if (p > actuation_max_period_us_.load(std::memory_order_relaxed)) {
      actuation_max_period_us_.store(p);
    }
  }
  actuation_last_wake_us_ = now_us;
}

JitterStats JitterMonitor::sensing_jitter() const {
  JitterStats s;
  std::uint64_t total = 0;
  for (const auto& b : bins_) total += b.load(std::memory_order_relaxed);
  s.samples = total;
  s.max_us = max_us_.load();
  if (total == 0) return s;
  std::uint64_t acc = 0;
  bool have50 = false;
  for (std::size_t i = 0; i < kJitterBins; ++i) {
    acc += bins_[i].load(std::memory_order_relaxed);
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

void JitterMonitor::Reset() {
  for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
  max_us_.store(0.0);
  actuation_max_period_us_.store(0.0);
}

}  // namespace ugv::firmware
