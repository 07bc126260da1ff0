#include "ugv/model/kinematics.h"

#include <cmath>

namespace ugv {

BodyTwist WheelsToTwist(const DiffDriveParams& p, WheelSpeeds w) {
  return {p.wheel_radius_m * (w.left_rad_s + w.right_rad_s) / 2.0,
          p.wheel_radius_m * (w.right_rad_s - w.left_rad_s) / p.track_width_m};
}

WheelSpeeds TwistToWheels(const DiffDriveParams& p, BodyTwist t) {
  const double half = t.omega_rad_s * p.track_width_m / 2.0;
  return {(t.v_m_s - half) / p.wheel_radius_m, (t.v_m_s + half) / p.wheel_radius_m};
}

Pose2 IntegrateUnicycle(const Pose2& q, BodyTwist t, double dt_s) {
  const double dpsi = t.omega_rad_s * dt_s;
  const double ds = t.v_m_s * dt_s;
  // Chord of the arc: ds * sinc(dpsi/2), along the mid-step heading.
  double sinc_half;
  const double h = dpsi / 2.0;
  if (std::abs(h) < 1e-4) {
    sinc_half = 1.0 - h * h / 6.0;  // error O(h^4) < 1e-17
  } else {
    sinc_half = std::sin(h) / h;
  }
  const double chord = ds * sinc_half;
  const double mid = q.psi_rad + h;
  return {q.x_m + chord * std::cos(mid), q.y_m + chord * std::sin(mid),
          WrapAngle(q.psi_rad + dpsi)};
}

const Pose2& Odometry::Update(WheelSpeeds w, double dt_s) {
  twist_ = WheelsToTwist(params_, w);
  pose_ = IntegrateUnicycle(pose_, twist_, dt_s);
  return pose_;
}

}  // namespace ugv
