#include "ugv/client/wheel_speed.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ugv::client {

WheelSpeedEstimator::WheelSpeedEstimator(double wheel_radius_m, double min_period_s)
    : r_m_(wheel_radius_m), min_period_s_(min_period_s) {
  if (!(wheel_radius_m > 0) || !std::isfinite(wheel_radius_m))
    throw std::invalid_argument("wheel radius " + std::to_string(wheel_radius_m) +
                                " m must be > 0");
  if (!(min_period_s >= 0) || !std::isfinite(min_period_s))
    throw std::invalid_argument("wheel speed period " + std::to_string(min_period_s) +
                                " s must be >= 0");
}

std::optional<WheelSpeeds> WheelSpeedEstimator::Update(std::uint64_t t_us, double l_m, double r_m) {
  if (!std::isfinite(l_m) || !std::isfinite(r_m)) return std::nullopt;
  if (!have_ || t_us < t0_us_) {
    have_ = true;
    t0_us_ = t_us;
    left0_m_ = l_m;
    right0_m_ = r_m;
    return std::nullopt;
  }
  if (t_us == t0_us_) return std::nullopt;
  const double dt_s = 1e-6 * static_cast<double>(t_us - t0_us_);
  // 1 ms slack: telemetry ticks are not exactly periodic.
  if (dt_s < min_period_s_ - 1e-3) return std::nullopt;
  WheelSpeeds s;
  s.left_m_s = (l_m - left0_m_) / dt_s;
  s.right_m_s = (r_m - right0_m_) / dt_s;
  s.left_rad_s = s.left_m_s / r_m_;
  s.right_rad_s = s.right_m_s / r_m_;
  s.dt_s = dt_s;
  t0_us_ = t_us;
  left0_m_ = l_m;
  right0_m_ = r_m;
  return s;
}

}  // namespace ugv::client
