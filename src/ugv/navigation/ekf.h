#pragma once
// Extended Kalman filter for the planar pose of the Devastator (docs/navigation.md,
// thesis §3.2.2), in the spirit of robot_localization's two_d_mode: the filter
// core depends only on Eigen; ROS and the companion are thin wrappers.
//
// State (named indices in EkfIndex):
//   x = [x_m, y_m, psi_rad, v_m_s, omega_rad_s, b_gyro_rad_s]
// with (x, y, psi) the pose in the world frame, v the forward speed and omega
// the yaw rate in the body frame, b the additive bias of the yaw-rate gyro.
//
// Prediction over dt (unicycle of thesis §2.2, docs/conventions.md, second order: the
// mid-step heading, exact for a straight line and O(omega^2 dt^3) on an arc):
//   psi_m = psi + omega dt / 2
//   x'    = x + v dt cos(psi_m)        y' = y + v dt sin(psi_m)
//   psi'  = wrap(psi + omega dt)       v' = v,  omega' = omega,  b' = b
//   P'    = F P F^T + Q dt,  F = d f / d x,
//   Q = diag(q_pos, q_pos, q_psi, q_v, q_omega, q_b) + q_slip |v| [c^2 cs; cs s^2]
//   (noise densities per second, robot_localization style; the slip term adds
//   position variance along the mid-step heading (c, s) = (cos, sin)(psi_m),
//   because track slip grows with the distance driven and acts along the tracks).
// dt is clamped to max_dt_s; a negative or non-finite dt is rejected.
//
// Corrections, each z = h(x) + n, n ~ N(0, R):
//   wheel speeds  z = [omega_L, omega_R],  h = [(v - omega B/2)/r, (v + omega B/2)/r]
//   wheel twist   z = [v, omega],          h = [v, omega]  (odometry already converted)
//   gyro          z = omega_z,             h = omega + b
//   heading       z = psi_mag,             h = psi   (calibrated magnetometer heading)
// Innovation nu = z - h(x) (heading: wrap(z - psi)), S = H P H^T + R,
// Mahalanobis gate: reject when d^2 = nu^T S^-1 nu > gate threshold (chi-square
// quantile for dim z degrees of freedom), K = P H^T S^-1, x += K nu (psi wrapped),
// Joseph form P = (I - K H) P (I - K H)^T + K R K^T (stays symmetric positive
// semi-definite under rounding, unlike (I - K H) P).
// A measurement with a NaN/inf value or variance, or a non-positive variance,
// is rejected and counted, never applied.
//
// r and B are the filter's own effective geometry: on tracks the yaw rate from
// the encoders is larger than the true one (skid-steer slip), so B is the
// effective track separation, not the mechanical one (docs/navigation.md).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "ugv/core/pose.h"
#include "ugv/model/kinematics.h"

namespace ugv {

/// Named indices into the EKF state vector and covariance.
enum EkfIndex : int {
  kEkfX = 0,
  kEkfY = 1,
  kEkfPsi = 2,
  kEkfV = 3,
  kEkfOmega = 4,
  kEkfGyroBias = 5,
  kEkfStateSize = 6,
};

using EkfVector = Eigen::Matrix<double, kEkfStateSize, 1>;
using EkfMatrix = Eigen::Matrix<double, kEkfStateSize, kEkfStateSize>;

/// Process noise densities (variance per second of prediction). All >= 0.
struct EkfProcessNoise {
  double position_m2_s = 1e-6;      ///< q_pos: isotropic position diffusion
  double slip_m2_per_m = 3e-4;      ///< q_slip: along-track position variance per metre driven
  double heading_rad2_s = 1e-5;     ///< q_psi
  double speed_m2_s3 = 0.1;         ///< q_v: forward-acceleration white noise
  double yaw_rate_rad2_s3 = 1.0;    ///< q_omega: yaw-acceleration white noise
  double gyro_bias_rad2_s3 = 4e-8;  ///< q_b: bias random walk (= walk density^2)
};

/// Sensor noise the wrappers attach to measurements they build (1-sigma, > 0).
/// A measurement carries its own variance, so a source that knows better
/// (a ROS message's covariance) can supply it instead.
struct EkfSensorNoise {
  double wheel_speed_rad_s = 0.12;  ///< per wheel: encoder quantisation + straight-line slip
  double wheel_turn_fraction =
      0.05;  ///< per-wheel sigma grows by this fraction of |omega_R - omega_L|
  double gyro_rad_s = 0.003;
  double heading_rad = 0.015;  ///< calibrated magnetometer heading
};

/// Mahalanobis gates: chi-square thresholds on d^2 (defaults: 0.999 quantiles).
struct EkfGating {
  bool enabled = true;
  double wheel_chi2 = 13.816;    ///< 2 degrees of freedom
  double gyro_chi2 = 10.828;     ///< 1 degree of freedom
  double heading_chi2 = 10.828;  ///< 1 degree of freedom
};

/// Initial 1-sigma uncertainty of the state at Reset (> 0).
struct EkfInitialSigma {
  double position_m = 0.001;
  double heading_rad = 0.02;
  double speed_m_s = 0.01;
  double yaw_rate_rad_s = 0.01;
  double gyro_bias_rad_s = 0.02;
};

struct EkfParams {
  DiffDriveParams geometry{0.02469, 0.2082};  ///< effective r [m] and B [m] for the wheel model
  EkfProcessNoise process;
  EkfSensorNoise sensors;
  EkfGating gating;
  EkfInitialSigma initial;
  double max_dt_s = 0.5;  ///< prediction step clamp [s], > 0
};

/// Throws InputError naming the first parameter out of its range.
void ValidateEkfParams(const EkfParams& p);
/// Loads parameters from YAML (config/ekf.yaml); every key optional, unknown keys are errors.
EkfParams LoadEkfParams(const std::string& path);
/// The bundled default file, config/ekf.yaml in the source tree.
std::string DefaultEkfParamsPath();

/// Filter state: mean, covariance and the time it refers to.
struct EkfState {
  EkfVector x = EkfVector::Zero();
  EkfMatrix P = EkfMatrix::Identity();
  double time_s = 0.0;

  Pose2 pose() const { return {x(kEkfX), x(kEkfY), x(kEkfPsi)}; }
  BodyTwist twist() const { return {x(kEkfV), x(kEkfOmega)}; }
};

// ---- Measurements (separate types; variances in the measurement) ----------

struct WheelSpeedMeasurement {
  WheelSpeeds speed;               ///< encoder speeds [rad/s]
  double left_var_rad2_s2 = 0.0;   ///< > 0
  double right_var_rad2_s2 = 0.0;  ///< > 0
};

struct TwistMeasurement {
  BodyTwist twist;                                           ///< wheel odometry twist
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  ///< over (v, omega), SPD
};

struct GyroMeasurement {
  double yaw_rate_rad_s = 0.0;
  double var_rad2_s2 = 0.0;  ///< > 0
};

struct HeadingMeasurement {
  double heading_rad = 0.0;  ///< world-frame psi from the calibrated magnetometer
  double var_rad2 = 0.0;     ///< > 0
};

/// Builders that attach the configured sensor noise.
WheelSpeedMeasurement MakeWheelSpeedMeasurement(const EkfSensorNoise& n, WheelSpeeds w);
GyroMeasurement MakeGyroMeasurement(const EkfSensorNoise& n, double yaw_rate_rad_s);
HeadingMeasurement MakeHeadingMeasurement(const EkfSensorNoise& n, double heading_rad);

// ---- Step results ---------------------------------------------------------

enum class PredictStatus { kPredicted, kClamped, kZeroDt, kRejectedDt };
enum class CorrectionStatus { kAccepted, kGated, kNonFinite, kBadVariance };
const char* ToString(CorrectionStatus s);

struct CorrectionResult {
  CorrectionStatus status = CorrectionStatus::kAccepted;
  double mahalanobis_sq = 0.0;  ///< d^2 = nu^T S^-1 nu (NaN when not computed)
  int dof = 0;                  ///< dimension of the measurement
};

// ---- The filter as free functions of (params, state, input) -> next state --

/// Initial state at a known pose at rest, covariance from params.initial.
EkfState MakeInitialEkfState(const EkfParams& p, const Pose2& pose, double time_s = 0.0,
                             double gyro_bias_rad_s = 0.0);
PredictStatus EkfPredict(const EkfParams& p, double dt_s, EkfState& s);
CorrectionResult EkfCorrect(const EkfParams& p, const WheelSpeedMeasurement& z, EkfState& s);
CorrectionResult EkfCorrect(const EkfParams& p, const TwistMeasurement& z, EkfState& s);
CorrectionResult EkfCorrect(const EkfParams& p, const GyroMeasurement& z, EkfState& s);
CorrectionResult EkfCorrect(const EkfParams& p, const HeadingMeasurement& z, EkfState& s);

// ---- Output like nav_msgs/Odometry ---------------------------------------

/// Row-major 6x6 covariance over (x, y, z, rot_x, rot_y, rot_z), as in
/// nav_msgs/Odometry. In 2-D the z / roll / pitch rows are decoupled with a
/// tiny variance (robot_localization's two_d_mode) so the matrix stays SPD.
using Covariance6 = std::array<double, 36>;
inline constexpr double kTwoDUnusedVariance = 1e-9;

struct OdometryEstimate {
  double time_s = 0.0;
  Pose2 pose;       ///< world frame ("odom")
  BodyTwist twist;  ///< body frame ("base_link")
  double gyro_bias_rad_s = 0.0;
  Covariance6 pose_covariance{};
  Covariance6 twist_covariance{};
  double gyro_bias_var_rad2_s2 = 0.0;

  double Cov(const Covariance6& c, int row, int col) const {
    return c[static_cast<std::size_t>(6 * row + col)];
  }
};

OdometryEstimate ToOdometry(const EkfState& s);

// ---- A filter object with bookkeeping ----------------------------------------

struct EkfStats {
  std::uint64_t predictions = 0;
  std::uint64_t dt_clamped = 0;
  std::uint64_t dt_rejected = 0;
  std::uint64_t late_measurements =
      0;  ///< stamped before the filter time: applied at the filter time
  std::uint64_t accepted = 0;
  std::uint64_t gated = 0;
  std::uint64_t non_finite = 0;    ///< NaN/inf value or variance
  std::uint64_t bad_variance = 0;  ///< non-positive variance / non-SPD covariance
};

class Ekf {
 public:
  /// Throws InputError when params are out of range.
  explicit Ekf(EkfParams params);

  void Reset(const Pose2& pose, double time_s = 0.0, double gyro_bias_rad_s = 0.0);
  /// Predicts by dt (clamped; rejected when negative or non-finite).
  PredictStatus Predict(double dt_s);
  /// Predicts to an absolute time; an earlier time counts as a late measurement.
  PredictStatus PredictTo(double time_s);

  template <typename Measurement>
  CorrectionResult Correct(const Measurement& z) {
    return Count(EkfCorrect(params_, z, state_));
  }

  const EkfState& state() const { return state_; }
  const EkfParams& params() const { return params_; }
  const EkfStats& stats() const { return stats_; }
  OdometryEstimate Output() const { return ToOdometry(state_); }

 private:
  CorrectionResult Count(CorrectionResult r);

  EkfParams params_;
  EkfState state_;
  EkfStats stats_;
};

}  // namespace ugv
