#pragma once
// Runs the EKF against the digital twin on a mission-like PWM sequence and
// records the normalised estimation error squared (NEES) at every step.
// Shared by the EKF tests; the magnetometer heading is computed with the exact
// inverse of the twin's hard/soft-iron distortion (what a perfect calibration
// gives), plus the twin's own noise.

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <vector>

#include "ugv/core/angles.h"
#include "ugv/model/twin.h"
#include "ugv/navigation/ekf.h"

namespace ugv::test {

struct PwmSegment {
  double left_us;
  double right_us;
  double duration_s;
};

/// The commands an APF + SMC mission produces (about 25 s): a step from rest
/// to the 45 % duty cap, gentle turns both ways within the SMC's +-0.1 yaw
/// command (+-2000 us differential), a slow-down and a stop.
inline std::vector<PwmSegment> MissionLikeSequence() {
  return {{0, 0, 1.0},        {9000, 9000, 3.0}, {8000, 10000, 3.0}, {9000, 9500, 4.0},
          {10000, 8000, 4.0}, {7000, 7600, 3.0}, {9000, 9000, 5.0},  {0, 0, 2.0}};
}

/// World-frame heading from a raw twin magnetometer sample, undoing the twin's
/// hard and soft iron exactly.
inline double CalibratedMagHeading(const TwinParams& p, const Eigen::Vector3d& mag_ut) {
  const auto& s = p.mag_soft_iron;
  Eigen::Matrix2d soft;
  soft << s[0], s[1], s[2], s[3];
  const Eigen::Vector2d m(mag_ut.x() - p.mag_hard_iron_ut[0], mag_ut.y() - p.mag_hard_iron_ut[1]);
  const Eigen::Vector2d b = soft.inverse() * m;
  return WrapAngle(p.mag_north_rad - std::atan2(b.y(), b.x()));
}

struct StepRecord {
  double time_s = 0.0;
  double nees = 0.0;            ///< full 6-state NEES
  double nees_pose = 0.0;       ///< (x, y, psi) block
  double nees_pose_bias = 0.0;  ///< (x, y, psi, b): the states whose truth is a point value
  EkfVector normalised_sq = EkfVector::Zero();  ///< e_i^2 / P_ii per state
  double position_error_m = 0.0;
  double heading_error_rad = 0.0;
  double bias_error_rad_s = 0.0;
  double bias_sigma_rad_s = 0.0;
};

struct TwinRunResult {
  std::vector<StepRecord> steps;
  EkfStats stats;
};

inline EkfVector TruthVector(const TwinTruth& t) {
  EkfVector x;
  x << t.pose.x_m, t.pose.y_m, t.pose.psi_rad, t.twist.v_m_s, t.twist.omega_rad_s,
      t.gyro_bias_rad_s;
  return x;
}

/// Twin at 10 Hz (or dt_s), EKF predicting and fusing wheel speeds, gyro and
/// heading each step.
inline TwinRunResult RunEkfOnTwin(const EkfParams& ep, std::uint64_t seed, double dt_s = 0.1,
                                  const std::vector<PwmSegment>& seq = MissionLikeSequence()) {
  const TwinParams tp = LoadTwinParams(DefaultTwinParamsPath());
  DevastatorTwin twin(tp, seed);
  twin.Reset();
  Ekf ekf(ep);
  ekf.Reset({}, 0.0);
  TwinRunResult out;
  for (const PwmSegment& seg : seq) {
    const int n = static_cast<int>(std::lround(seg.duration_s / dt_s));
    for (int k = 0; k < n; ++k) {
      twin.Step(seg.left_us, seg.right_us, dt_s);
      const TwinSensors& z = twin.sensors();
      ekf.PredictTo(z.time_s);
      ekf.Correct(MakeWheelSpeedMeasurement(ep.sensors, z.encoder_speed));
      ekf.Correct(MakeGyroMeasurement(ep.sensors, z.gyro_rad_s.z()));
      ekf.Correct(MakeHeadingMeasurement(ep.sensors, CalibratedMagHeading(tp, z.mag_ut)));
      const EkfState& s = ekf.state();
      EkfVector e = s.x - TruthVector(twin.truth());
      e(kEkfPsi) = WrapAngle(e(kEkfPsi));
      StepRecord r;
      r.time_s = z.time_s;
      r.nees = e.dot(s.P.ldlt().solve(e));
      const Eigen::Vector3d ep3 = e.head<3>();
      r.nees_pose = ep3.dot(s.P.topLeftCorner<3, 3>().ldlt().solve(ep3));
      Eigen::Vector4d e4(e(kEkfX), e(kEkfY), e(kEkfPsi), e(kEkfGyroBias));
      Eigen::Matrix4d P4;
      constexpr int kIdx[4] = {kEkfX, kEkfY, kEkfPsi, kEkfGyroBias};
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) P4(i, j) = s.P(kIdx[i], kIdx[j]);
      r.nees_pose_bias = e4.dot(P4.ldlt().solve(e4));
      r.normalised_sq = e.cwiseProduct(e).cwiseQuotient(s.P.diagonal());
      r.position_error_m = std::hypot(e(kEkfX), e(kEkfY));
      r.heading_error_rad = e(kEkfPsi);
      r.bias_error_rad_s = e(kEkfGyroBias);
      r.bias_sigma_rad_s = std::sqrt(s.P(kEkfGyroBias, kEkfGyroBias));
      out.steps.push_back(r);
    }
  }
  out.stats = ekf.stats();
  return out;
}

}  // namespace ugv::test
