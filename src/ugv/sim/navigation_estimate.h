#pragma once
// The pose the simulated robot navigates on (docs/navigation.md, "The navigation
// estimate"): wheel odometry with the nominal geometry (the thesis's navigation), or the
// project's EKF (navigation/ekf.h) fed, each sample, with
//   wheel speeds   the measured encoder speeds (with the run's noise);
//   gyro           the twin's gyro (bias, bias walk and noise of config/devastator_twin.yaml);
//                  on an identified plant, synthesised from the true heading change:
//                  omega_g = wrap(psi(t+Ts) - psi(t)) / Ts + b + n,  b a random walk from
//                  the twin's bias with its walk density, n ~ N(0, gyro_noise_rad_s^2);
//   heading        the twin's magnetometer through the exact inverse of its hard and
//                  soft iron (a perfect calibration, mag_calibration.h), so its noise is
//                  the twin's 0.3 uT on a 23 uT field; on an identified plant the true
//                  heading + N(0, (mag_noise_ut / mag_horizontal_ut)^2).
// The EKF's wheel model is the plant's ground contact as the robot's configuration
// knows it: on the twin the effective geometry fitted in config/ekf.yaml, on an
// identified plant (whose simulated ground contact is the nominal kinematics) the
// nominal r, B. Every draw comes from the sensor stream's own seed: a run is
// deterministic for its seed.
//
// Lock-out. A gate that rejects a sensor sample after sample (after a turn-rate step the
// filter did not expect, e.g. a recovery's spin) would leave the filter on a wrong state
// for good, the magnetometer gated for ever. As PX4's EKF2 resets a state whose
// measurements keep failing their innovation test, after kGyroLockout gated gyro samples
// in a row the yaw-rate variance P(omega, omega), and after kHeadingLockout gated headings
// in a row the heading variance P(psi, psi), is raised by the innovation squared (the
// measurement then passes its gate) and the measurement applied again.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/model/kinematics.h"
#include "ugv/model/twin.h"
#include "ugv/navigation/ekf.h"

namespace ugv {

struct Mission;

enum class EstimateKind { kOdometry, kEkf };
/// "odometry", "ekf".
const char* EstimateName(EstimateKind k);
/// The names `estimate:` accepts.
std::vector<std::string> EstimateNames();
/// The mission's navigation estimate: navigation.estimate, or when it is "" the EKF
/// whenever the planner runs (PlannerEnabled) and odometry otherwise (the thesis).
EstimateKind MissionEstimate(const Mission& m);

/// One sample of the simulated attitude sensors.
struct AttitudeSample {
  double gyro_rad_s = 0.0;   ///< yaw rate, bias and noise included
  double heading_rad = 0.0;  ///< calibrated magnetometer heading
};

/// The twin's sensors as the robot reads them: gyro z and the magnetometer heading
/// through the exact inverse of the twin's hard and soft iron.
AttitudeSample TwinAttitude(const DevastatorTwin& twin);

/// Synthesised gyro and magnetometer for a plant without them (an identified model),
/// with the twin's sensor noise.
class SyntheticAttitude {
 public:
  SyntheticAttitude(const TwinParams& p, std::uint64_t seed);
  void Reset();
  /// The sample after the true heading went from psi_before to psi_after over dt.
  AttitudeSample Sample(double psi_before_rad, double psi_after_rad, double dt_s);

 private:
  TwinParams params_;
  std::uint64_t seed_;
  Rng rng_;
  double bias_rad_s_ = 0.0;
};

/// The twin configuration (config/devastator_twin.yaml, read once per process), whose
/// sensor noise SyntheticAttitude gives an identified plant.
const TwinParams& SimSensorTwinParams();
/// The EKF parameters of config/ekf.yaml (read once per process) with `geometry` as the
/// wheel model when given.
EkfParams SimEkfParams(const std::optional<DiffDriveParams>& geometry = std::nullopt);

/// Odometry or the EKF, as one estimate.
class NavigationEstimate {
 public:
  /// `odometry_geometry`: the nominal r, B of odometry; `ekf`: the filter's parameters.
  NavigationEstimate(EstimateKind kind, const DiffDriveParams& odometry_geometry,
                     const EkfParams& ekf, const Pose2& start);
  void Reset(const Pose2& start);
  /// Advances by dt with the wheel speeds measured over it and (EKF) the attitude sample
  /// at its end.
  void Update(const WheelSpeeds& measured, const AttitudeSample& attitude, double dt_s);
  EstimateKind kind() const { return kind_; }
  Pose2 pose() const { return kind_ == EstimateKind::kEkf ? ekf_.pose() : odometry_.pose(); }
  BodyTwist twist() const { return kind_ == EstimateKind::kEkf ? ekf_.twist() : odometry_.twist(); }
  const EkfState& ekf_state() const { return ekf_; }
  /// Lock-outs undone (see the header comment), gyro and heading.
  int gyro_resets() const { return gyro_resets_; }
  int heading_resets() const { return heading_resets_; }

  static constexpr int kGyroLockout = 2;     ///< gated gyro samples in a row
  static constexpr int kHeadingLockout = 5;  ///< gated headings in a row (0.5 s at 10 Hz)

 private:
  EstimateKind kind_;
  Odometry odometry_;
  EkfParams params_;
  EkfState ekf_;
  int gyro_gated_ = 0, heading_gated_ = 0;
  int gyro_resets_ = 0, heading_resets_ = 0;
};

}  // namespace ugv
