#include "ugv/navigation/ekf.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

struct NamedValue {
  const char* group;
  const char* key;
  double* value;
  bool strictly_positive;  ///< > 0 (else >= 0)
  /// The largest plausible value: beyond it no ground robot's filter is meant (a
  /// 10 m wheel, a 10^6 variance), and the covariance arithmetic overflows soon after.
  double max;
};

std::array<NamedValue, 21> ParamTable(EkfParams& p) {
  return {{
      {"geometry", "wheel_radius_m", &p.geometry.wheel_radius_m, true, 10.0},
      {"geometry", "track_width_m", &p.geometry.track_width_m, true, 10.0},
      {"process", "position_m2_s", &p.process.position_m2_s, false, 1e6},
      {"process", "slip_m2_per_m", &p.process.slip_m2_per_m, false, 1e6},
      {"process", "heading_rad2_s", &p.process.heading_rad2_s, false, 1e6},
      {"process", "speed_m2_s3", &p.process.speed_m2_s3, false, 1e6},
      {"process", "yaw_rate_rad2_s3", &p.process.yaw_rate_rad2_s3, false, 1e6},
      {"process", "gyro_bias_rad2_s3", &p.process.gyro_bias_rad2_s3, false, 1e6},
      {"sensors", "wheel_speed_rad_s", &p.sensors.wheel_speed_rad_s, true, 1e6},
      {"sensors", "wheel_turn_fraction", &p.sensors.wheel_turn_fraction, false, 10.0},
      {"sensors", "gyro_rad_s", &p.sensors.gyro_rad_s, true, 1e6},
      {"sensors", "heading_rad", &p.sensors.heading_rad, true, 1e6},
      {"gating", "wheel_chi2", &p.gating.wheel_chi2, true, 1e6},
      {"gating", "gyro_chi2", &p.gating.gyro_chi2, true, 1e6},
      {"gating", "heading_chi2", &p.gating.heading_chi2, true, 1e6},
      {"initial", "position_m", &p.initial.position_m, true, 1e6},
      {"initial", "heading_rad", &p.initial.heading_rad, true, 1e6},
      {"initial", "speed_m_s", &p.initial.speed_m_s, true, 1e6},
      {"initial", "yaw_rate_rad_s", &p.initial.yaw_rate_rad_s, true, 1e6},
      {"initial", "gyro_bias_rad_s", &p.initial.gyro_bias_rad_s, true, 1e6},
      {"timing", "max_dt_s", &p.max_dt_s, true, 3600.0},
  }};
}

constexpr const char* kGroups[] = {"geometry", "process", "sensors", "gating", "initial", "timing"};

/// Generic correction for a measurement of dimension M with Jacobian H.
/// `angle_row` (or -1) is the row whose innovation is an angle; `gate` the
/// chi-square threshold (ignored when gating is off).
template <int M>
CorrectionResult CorrectLinearised(const EkfParams& p, const Eigen::Matrix<double, M, 1>& nu,
                                   const Eigen::Matrix<double, M, kEkfStateSize>& H,
                                   const Eigen::Matrix<double, M, M>& R, double gate, EkfState& s) {
  CorrectionResult r;
  r.dof = M;
  r.mahalanobis_sq = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Matrix<double, M, M> S = H * s.P * H.transpose() + R;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    r.status = CorrectionStatus::kBadVariance;
    return r;
  }
  r.mahalanobis_sq = nu.dot(llt.solve(nu));
  if (!std::isfinite(r.mahalanobis_sq)) {
    r.status = CorrectionStatus::kNonFinite;
    return r;
  }
  if (p.gating.enabled && r.mahalanobis_sq > gate) {
    r.status = CorrectionStatus::kGated;
    return r;
  }
  // K = P H^T S^-1, computed as (S^-1 H P)^T since S and P are symmetric.
  const Eigen::Matrix<double, M, kEkfStateSize> HP = H * s.P;
  const Eigen::Matrix<double, kEkfStateSize, M> K = llt.solve(HP).transpose();
  s.x += K * nu;
  s.x(kEkfPsi) = WrapAngle(s.x(kEkfPsi));
  // The Joseph form (I - KH) P (I - KH)^T + K R K^T, evaluated as A = P - K (HP),
  // A - (A H^T) K^T + K R K^T: the same expression with rank-M updates instead of
  // 6 x 6 products.
  const EkfMatrix A = s.P - K * HP;
  s.P = A - (A * H.transpose()) * K.transpose() + K * R * K.transpose();
  s.P = 0.5 * (s.P + s.P.transpose());
  r.status = CorrectionStatus::kAccepted;
  return r;
}

CorrectionResult Rejected(CorrectionStatus status, int dof) {
  return {status, std::numeric_limits<double>::quiet_NaN(), dof};
}

/// Discrete process noise over dt, diagonal in the rates and scaled by dt as
/// in robot_localization: v, omega and b random walks, heading and isotropic
/// position random walks, and a slip random walk along the mid-step heading.
/// The dt^3/3 position terms of a continuous white-acceleration model are left
/// out on purpose: encoders and gyro measure the average rate over the step,
/// so the position does not drift with the within-step acceleration, and those
/// terms made the filter several times too pessimistic on the twin
/// (docs/navigation.md).
EkfMatrix ProcessNoise(const EkfProcessNoise& q, double v_m_s, double c, double sn, double dt_s) {
  EkfMatrix Q = EkfMatrix::Zero();
  const double q_pos = q.position_m2_s * dt_s;
  // Track slip acts along the tracks: it lengthens or shortens the path, it
  // does not move the robot sideways (the twin has no side slip either).
  const double q_along = q.slip_m2_per_m * std::abs(v_m_s) * dt_s;
  Q(kEkfX, kEkfX) = q_pos + q_along * c * c;
  Q(kEkfY, kEkfY) = q_pos + q_along * sn * sn;
  Q(kEkfX, kEkfY) = Q(kEkfY, kEkfX) = q_along * c * sn;
  Q(kEkfPsi, kEkfPsi) = q.heading_rad2_s * dt_s;
  Q(kEkfV, kEkfV) = q.speed_m2_s3 * dt_s;
  Q(kEkfOmega, kEkfOmega) = q.yaw_rate_rad2_s3 * dt_s;
  Q(kEkfGyroBias, kEkfGyroBias) = q.gyro_bias_rad2_s3 * dt_s;
  return Q;
}

}  // namespace

const char* ToString(CorrectionStatus s) {
  switch (s) {
    case CorrectionStatus::kAccepted:
      return "accepted";
    case CorrectionStatus::kGated:
      return "gated";
    case CorrectionStatus::kNonFinite:
      return "non-finite";
    case CorrectionStatus::kBadVariance:
      return "bad-variance";
  }
  return "unknown";
}

void ValidateEkfParams(const EkfParams& p_in) {
  EkfParams p = p_in;
  for (const NamedValue& v : ParamTable(p)) {
    const double x = *v.value;
    const bool ok = std::isfinite(x) && (v.strictly_positive ? x > 0.0 : x >= 0.0) && x <= v.max;
    if (!ok)
      throw InputError(fmt::format("ekf parameter {}.{} = {:g} is out of range (0 {} x <= {:g})",
                                   v.group, v.key, x, v.strictly_positive ? "<" : "<=", v.max));
  }
}

EkfParams LoadEkfParams(const std::string& path) {
  YamlMap root(LoadYamlFile(path), path);
  EkfParams p;
  root.Integer("version", 1);
  root.String("name", "");
  for (const char* group : kGroups) {
    if (!root.Has(group)) continue;
    YamlMap g = root.Map(group);
    for (const NamedValue& v : ParamTable(p)) {
      if (std::string(v.group) == group) *v.value = g.Number(v.key, *v.value);
    }
    if (std::string(group) == "gating") p.gating.enabled = g.Boolean("enabled", p.gating.enabled);
    g.RejectUnknownKeys();
  }
  root.RejectUnknownKeys();
  try {
    ValidateEkfParams(p);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", path, e.what()));
  }
  return p;
}

std::string DefaultEkfParamsPath() { return std::string(UGV_SOURCE_DIR) + "/config/ekf.yaml"; }

WheelSpeedMeasurement MakeWheelSpeedMeasurement(const EkfSensorNoise& n, WheelSpeeds w) {
  // Track slip makes the encoder yaw rate wrong in proportion to how hard the
  // robot turns; quantisation sets the floor.
  const double sigma =
      n.wheel_speed_rad_s + n.wheel_turn_fraction * std::abs(w.right_rad_s - w.left_rad_s);
  return {w, sigma * sigma, sigma * sigma};
}

GyroMeasurement MakeGyroMeasurement(const EkfSensorNoise& n, double yaw_rate_rad_s) {
  return {yaw_rate_rad_s, n.gyro_rad_s * n.gyro_rad_s};
}

HeadingMeasurement MakeHeadingMeasurement(const EkfSensorNoise& n, double heading_rad) {
  return {heading_rad, n.heading_rad * n.heading_rad};
}

EkfState MakeInitialEkfState(const EkfParams& p, const Pose2& pose, double time_s,
                             double gyro_bias_rad_s) {
  EkfState s;
  s.x.setZero();
  s.x(kEkfX) = pose.x_m;
  s.x(kEkfY) = pose.y_m;
  s.x(kEkfPsi) = WrapAngle(pose.psi_rad);
  s.x(kEkfGyroBias) = gyro_bias_rad_s;
  const auto sq = [](double v) { return v * v; };
  EkfVector d;
  d << sq(p.initial.position_m), sq(p.initial.position_m), sq(p.initial.heading_rad),
      sq(p.initial.speed_m_s), sq(p.initial.yaw_rate_rad_s), sq(p.initial.gyro_bias_rad_s);
  s.P = d.asDiagonal();
  s.time_s = time_s;
  return s;
}

PredictStatus EkfPredict(const EkfParams& p, double dt_s, EkfState& s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) return PredictStatus::kRejectedDt;
  if (dt_s == 0.0) return PredictStatus::kZeroDt;
  PredictStatus status = PredictStatus::kPredicted;
  if (dt_s > p.max_dt_s) {
    dt_s = p.max_dt_s;
    status = PredictStatus::kClamped;
  }
  const double psi = s.x(kEkfPsi), v = s.x(kEkfV), w = s.x(kEkfOmega);
  const double psi_m = psi + 0.5 * w * dt_s;
  const double c = std::cos(psi_m), sn = std::sin(psi_m);

  // F = I except in rows x, y (columns psi, v, omega) and psi (column omega).
  const double fx_psi = -v * dt_s * sn, fx_v = dt_s * c, fx_w = 0.5 * dt_s * fx_psi;
  const double fy_psi = v * dt_s * c, fy_v = dt_s * sn, fy_w = 0.5 * dt_s * fy_psi;
  const double fpsi_w = dt_s;

  s.x(kEkfX) += v * dt_s * c;
  s.x(kEkfY) += v * dt_s * sn;
  s.x(kEkfPsi) = WrapAngle(psi + w * dt_s);

  // F P F^T without the 6 x 6 products: the rows, then the columns, that F changes (each
  // from rows or columns that F leaves as they are, or that were not yet changed).
  EkfMatrix& P = s.P;
  P.row(kEkfX) += fx_psi * P.row(kEkfPsi) + fx_v * P.row(kEkfV) + fx_w * P.row(kEkfOmega);
  P.row(kEkfY) += fy_psi * P.row(kEkfPsi) + fy_v * P.row(kEkfV) + fy_w * P.row(kEkfOmega);
  P.row(kEkfPsi) += fpsi_w * P.row(kEkfOmega);
  P.col(kEkfX) += fx_psi * P.col(kEkfPsi) + fx_v * P.col(kEkfV) + fx_w * P.col(kEkfOmega);
  P.col(kEkfY) += fy_psi * P.col(kEkfPsi) + fy_v * P.col(kEkfV) + fy_w * P.col(kEkfOmega);
  P.col(kEkfPsi) += fpsi_w * P.col(kEkfOmega);
  s.P += ProcessNoise(p.process, v, c, sn, dt_s);
  s.P = 0.5 * (s.P + s.P.transpose());
  s.time_s += dt_s;
  return status;
}

CorrectionResult EkfCorrect(const EkfParams& p, const WheelSpeedMeasurement& z, EkfState& s) {
  const double vals[] = {z.speed.left_rad_s, z.speed.right_rad_s, z.left_var_rad2_s2,
                         z.right_var_rad2_s2};
  for (double v : vals)
    if (!std::isfinite(v)) return Rejected(CorrectionStatus::kNonFinite, 2);
  if (!(z.left_var_rad2_s2 > 0.0) || !(z.right_var_rad2_s2 > 0.0))
    return Rejected(CorrectionStatus::kBadVariance, 2);
  const double r = p.geometry.wheel_radius_m, half_b = 0.5 * p.geometry.track_width_m;
  Eigen::Matrix<double, 2, kEkfStateSize> H = Eigen::Matrix<double, 2, kEkfStateSize>::Zero();
  H(0, kEkfV) = 1.0 / r;
  H(0, kEkfOmega) = -half_b / r;
  H(1, kEkfV) = 1.0 / r;
  H(1, kEkfOmega) = half_b / r;
  const Eigen::Vector2d zv(z.speed.left_rad_s, z.speed.right_rad_s);
  const Eigen::Vector2d nu = zv - H * s.x;
  const Eigen::Matrix2d R = Eigen::Vector2d(z.left_var_rad2_s2, z.right_var_rad2_s2).asDiagonal();
  return CorrectLinearised<2>(p, nu, H, R, p.gating.wheel_chi2, s);
}

CorrectionResult EkfCorrect(const EkfParams& p, const TwistMeasurement& z, EkfState& s) {
  if (!std::isfinite(z.twist.v_m_s) || !std::isfinite(z.twist.omega_rad_s) ||
      !z.covariance.allFinite())
    return Rejected(CorrectionStatus::kNonFinite, 2);
  const Eigen::Matrix2d R = 0.5 * (z.covariance + z.covariance.transpose());
  if (!(R(0, 0) > 0.0) || !(R(1, 1) > 0.0) || R.determinant() <= 0.0)
    return Rejected(CorrectionStatus::kBadVariance, 2);
  Eigen::Matrix<double, 2, kEkfStateSize> H = Eigen::Matrix<double, 2, kEkfStateSize>::Zero();
  H(0, kEkfV) = 1.0;
  H(1, kEkfOmega) = 1.0;
  const Eigen::Vector2d nu(z.twist.v_m_s - s.x(kEkfV), z.twist.omega_rad_s - s.x(kEkfOmega));
  return CorrectLinearised<2>(p, nu, H, R, p.gating.wheel_chi2, s);
}

CorrectionResult EkfCorrect(const EkfParams& p, const GyroMeasurement& z, EkfState& s) {
  if (!std::isfinite(z.yaw_rate_rad_s) || !std::isfinite(z.var_rad2_s2))
    return Rejected(CorrectionStatus::kNonFinite, 1);
  if (!(z.var_rad2_s2 > 0.0)) return Rejected(CorrectionStatus::kBadVariance, 1);
  Eigen::Matrix<double, 1, kEkfStateSize> H = Eigen::Matrix<double, 1, kEkfStateSize>::Zero();
  H(0, kEkfOmega) = 1.0;
  H(0, kEkfGyroBias) = 1.0;
  const Eigen::Matrix<double, 1, 1> nu(z.yaw_rate_rad_s - s.x(kEkfOmega) - s.x(kEkfGyroBias));
  const Eigen::Matrix<double, 1, 1> R(z.var_rad2_s2);
  return CorrectLinearised<1>(p, nu, H, R, p.gating.gyro_chi2, s);
}

CorrectionResult EkfCorrect(const EkfParams& p, const HeadingMeasurement& z, EkfState& s) {
  if (!std::isfinite(z.heading_rad) || !std::isfinite(z.var_rad2))
    return Rejected(CorrectionStatus::kNonFinite, 1);
  if (!(z.var_rad2 > 0.0)) return Rejected(CorrectionStatus::kBadVariance, 1);
  Eigen::Matrix<double, 1, kEkfStateSize> H = Eigen::Matrix<double, 1, kEkfStateSize>::Zero();
  H(0, kEkfPsi) = 1.0;
  // The innovation is the short way round: 3.1 rad measured against -3.1 rad
  // estimated is a 0.08 rad error, not 6.2 rad.
  const Eigen::Matrix<double, 1, 1> nu(AngleDiff(z.heading_rad, s.x(kEkfPsi)));
  const Eigen::Matrix<double, 1, 1> R(z.var_rad2);
  return CorrectLinearised<1>(p, nu, H, R, p.gating.heading_chi2, s);
}

OdometryEstimate ToOdometry(const EkfState& s) {
  OdometryEstimate o;
  o.time_s = s.time_s;
  o.pose = s.pose();
  o.twist = s.twist();
  o.gyro_bias_rad_s = s.x(kEkfGyroBias);
  o.gyro_bias_var_rad2_s2 = s.P(kEkfGyroBias, kEkfGyroBias);
  // nav_msgs order (x, y, z, rot_x, rot_y, rot_z): filter states map to rows
  // 0, 1, 5 of the pose and 0 (vx), 5 (wz) of the twist.
  constexpr int kPoseRows[3] = {0, 1, 5};
  constexpr int kPoseStates[3] = {kEkfX, kEkfY, kEkfPsi};
  constexpr int kTwistRows[2] = {0, 5};
  constexpr int kTwistStates[2] = {kEkfV, kEkfOmega};
  const auto at = [](int row, int col) { return static_cast<std::size_t>(6 * row + col); };
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      o.pose_covariance[at(kPoseRows[i], kPoseRows[j])] = s.P(kPoseStates[i], kPoseStates[j]);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      o.twist_covariance[at(kTwistRows[i], kTwistRows[j])] = s.P(kTwistStates[i], kTwistStates[j]);
  for (int k : {2, 3, 4}) o.pose_covariance[at(k, k)] = kTwoDUnusedVariance;
  for (int k : {1, 2, 3, 4}) o.twist_covariance[at(k, k)] = kTwoDUnusedVariance;
  return o;
}

Ekf::Ekf(EkfParams params) : params_(std::move(params)) {
  ValidateEkfParams(params_);
  Reset({});
}

void Ekf::Reset(const Pose2& pose, double time_s, double gyro_bias_rad_s) {
  state_ = MakeInitialEkfState(params_, pose, time_s, gyro_bias_rad_s);
  stats_ = {};
}

PredictStatus Ekf::Predict(double dt_s) {
  const PredictStatus st = EkfPredict(params_, dt_s, state_);
  switch (st) {
    case PredictStatus::kPredicted:
      ++stats_.predictions;
      break;
    case PredictStatus::kClamped:
      ++stats_.predictions;
      ++stats_.dt_clamped;
      break;
    case PredictStatus::kZeroDt:
      break;
    case PredictStatus::kRejectedDt:
      ++stats_.dt_rejected;
      break;
  }
  return st;
}

PredictStatus Ekf::PredictTo(double time_s) {
  if (!std::isfinite(time_s)) {
    ++stats_.dt_rejected;
    return PredictStatus::kRejectedDt;
  }
  if (time_s < state_.time_s) {
    ++stats_.late_measurements;
    return PredictStatus::kZeroDt;
  }
  const double target = time_s;
  const PredictStatus st = Predict(time_s - state_.time_s);
  // After a clamped step the filter clock still jumps to the target: the gap
  // was real, only its effect on the covariance is bounded.
  if (st == PredictStatus::kClamped) state_.time_s = target;
  return st;
}

CorrectionResult Ekf::Count(CorrectionResult r) {
  switch (r.status) {
    case CorrectionStatus::kAccepted:
      ++stats_.accepted;
      break;
    case CorrectionStatus::kGated:
      ++stats_.gated;
      break;
    case CorrectionStatus::kNonFinite:
      ++stats_.non_finite;
      break;
    case CorrectionStatus::kBadVariance:
      ++stats_.bad_variance;
      break;
  }
  return r;
}

}  // namespace ugv
