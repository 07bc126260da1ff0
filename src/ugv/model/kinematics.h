#pragma once
// Differential-drive and unicycle kinematics (thesis §2.2, docs/conventions.md).
//
//   unicycle:     x' = v cos(psi),  y' = v sin(psi),  psi' = omega
//   diff. drive:  v = r (omega_L + omega_R) / 2,  omega = r (omega_R - omega_L) / B
//
// r: sprocket (wheel) radius [m]; B: track separation [m]; omega_L/R: wheel
// angular velocities [rad/s], positive driving forward.

#include "ugv/core/pose.h"

namespace ugv {

struct DiffDriveParams {
  double wheel_radius_m = 0.0215;  ///< sprocket radius r, > 0
  double track_width_m = 0.18;     ///< track separation B (centre to centre), > 0
};

struct BodyTwist {
  double v_m_s = 0.0;        ///< forward speed in the body frame
  double omega_rad_s = 0.0;  ///< yaw rate, counter-clockwise positive
};

struct WheelSpeeds {
  double left_rad_s = 0.0;
  double right_rad_s = 0.0;
};

BodyTwist WheelsToTwist(const DiffDriveParams& p, WheelSpeeds w);
WheelSpeeds TwistToWheels(const DiffDriveParams& p, BodyTwist t);

/// Integrates the unicycle over dt for constant (v, omega): exact circular arc
/// (straight line when |omega dt| is tiny, using a series that is exact to
/// rounding there).
Pose2 IntegrateUnicycle(const Pose2& q, BodyTwist t, double dt_s);

/// Wheel odometry: integrates wheel speeds into a pose, exactly for wheel
/// speeds constant over each step.
class Odometry {
 public:
  explicit Odometry(DiffDriveParams params, Pose2 start = {}) : params_(params), pose_(start) {}
  void Reset(Pose2 start) {
    pose_ = start;
    twist_ = {};
  }
  /// Advances by dt with the wheel speeds measured over that step.
  const Pose2& Update(WheelSpeeds w, double dt_s);
  const Pose2& pose() const { return pose_; }
  const BodyTwist& twist() const { return twist_; }
  const DiffDriveParams& params() const { return params_; }

 private:
  DiffDriveParams params_;
  Pose2 pose_;
  BodyTwist twist_;
};

}  // namespace ugv
