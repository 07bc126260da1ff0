#include "ugv/sim/navigation_estimate.h"

#include <cmath>

#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/sim/mission.h"

namespace ugv {

const char* EstimateName(EstimateKind k) { return k == EstimateKind::kEkf ? "ekf" : "odometry"; }

std::vector<std::string> EstimateNames() { return {"odometry", "ekf"}; }

EstimateKind MissionEstimate(const Mission& m) {
  const std::string& e = m.navigation.estimate;
  if (e == "ekf") return EstimateKind::kEkf;
  if (e == "odometry") return EstimateKind::kOdometry;
  return PlannerEnabled(m) ? EstimateKind::kEkf : EstimateKind::kOdometry;
}

AttitudeSample TwinAttitude(const DevastatorTwin& twin) {
  const TwinParams& p = twin.params();
  const TwinSensors& z = twin.sensors();
  // The exact inverse of the twin's soft iron (2x2) after its hard iron.
  const auto& s = p.mag_soft_iron;
  const double mx = z.mag_ut.x() - p.mag_hard_iron_ut[0];
  const double my = z.mag_ut.y() - p.mag_hard_iron_ut[1];
  const double det = s[0] * s[3] - s[1] * s[2];
  const double bx = (s[3] * mx - s[1] * my) / det, by = (-s[2] * mx + s[0] * my) / det;
  return {z.gyro_rad_s.z(), WrapAngle(p.mag_north_rad - std::atan2(by, bx))};
}

SyntheticAttitude::SyntheticAttitude(const TwinParams& p, std::uint64_t seed)
    : params_(p), seed_(seed), rng_(seed) {
  Reset();
}

void SyntheticAttitude::Reset() {
  rng_ = Rng(seed_);
  bias_rad_s_ = params_.gyro_bias_rad_s;
}

AttitudeSample SyntheticAttitude::Sample(double psi_before_rad, double psi_after_rad, double dt_s) {
  bias_rad_s_ += params_.gyro_bias_walk_rad_s2 * std::sqrt(dt_s) * rng_.Normal();
  AttitudeSample a;
  a.gyro_rad_s = AngleDiff(psi_after_rad, psi_before_rad) / dt_s + bias_rad_s_ +
                 params_.gyro_noise_rad_s * rng_.Normal();
  const double heading_sigma = params_.mag_noise_ut / params_.mag_horizontal_ut;
  a.heading_rad = WrapAngle(psi_after_rad + heading_sigma * rng_.Normal());
  return a;
}

const TwinParams& SimSensorTwinParams() {
  static const TwinParams twin = LoadTwinParams(DefaultTwinParamsPath());
  return twin;
}

EkfParams SimEkfParams(const std::optional<DiffDriveParams>& geometry) {
  static const EkfParams file = LoadEkfParams(DefaultEkfParamsPath());
  EkfParams p = file;
  if (geometry) p.geometry = *geometry;
  return p;
}

NavigationEstimate::NavigationEstimate(EstimateKind kind, const DiffDriveParams& odometry_geometry,
                                       const EkfParams& ekf, const Pose2& start)
    : kind_(kind), odometry_(odometry_geometry, start), params_(ekf) {
  ValidateEkfParams(params_);
  Reset(start);
}

void NavigationEstimate::Reset(const Pose2& start) {
  odometry_.Reset(start);
  ekf_ = MakeInitialEkfState(params_, start);
  gyro_gated_ = heading_gated_ = gyro_resets_ = heading_resets_ = 0;
}

void NavigationEstimate::Update(const WheelSpeeds& measured, const AttitudeSample& attitude,
                                double dt_s) {
  if (kind_ == EstimateKind::kOdometry) {
    odometry_.Update(measured, dt_s);
    return;
  }
  // The encoders (and the gyro, as the twin's is read once per sample) give the rate over
  // the step just ended: they correct (v, omega) before the pose is predicted over that
  // step, so the pose integrates this step's rates rather than the last step's. Predicting
  // first lagged the heading by (omega_k - omega_k-1) Ts at every change of the turn rate,
  // 0.07 rad after a turn ended, enough for the magnetometer to be gated from then on.
  const EkfParams& p = params_;
  EkfCorrect(p, MakeWheelSpeedMeasurement(p.sensors, measured), ekf_);
  const GyroMeasurement gyro = MakeGyroMeasurement(p.sensors, attitude.gyro_rad_s);
  if (EkfCorrect(p, gyro, ekf_).status != CorrectionStatus::kGated) {
    gyro_gated_ = 0;
  } else if (++gyro_gated_ >= kGyroLockout) {
    const double nu = gyro.yaw_rate_rad_s - ekf_.x(kEkfOmega) - ekf_.x(kEkfGyroBias);
    ekf_.P(kEkfOmega, kEkfOmega) += nu * nu;
    EkfCorrect(p, gyro, ekf_);
    gyro_gated_ = 0;
    ++gyro_resets_;
  }
  EkfPredict(p, dt_s, ekf_);
  const HeadingMeasurement heading = MakeHeadingMeasurement(p.sensors, attitude.heading_rad);
  if (EkfCorrect(p, heading, ekf_).status != CorrectionStatus::kGated) {
    heading_gated_ = 0;
  } else if (++heading_gated_ >= kHeadingLockout) {
    const double nu = AngleDiff(heading.heading_rad, ekf_.x(kEkfPsi));
    ekf_.P(kEkfPsi, kEkfPsi) += nu * nu;
    EkfCorrect(p, heading, ekf_);
    heading_gated_ = 0;
    ++heading_resets_;
  }
}

}  // namespace ugv
