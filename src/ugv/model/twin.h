#pragma once
// Digital twin of the DFRobot Devastator (docs/twin.md): the "real robot" of this
// project. Deliberately richer than anything the identification or the
// controllers assume.
//
// Per side (i = L, R), referred to the sprocket (gearbox output) shaft:
//   H-bridge:   V_i = d_i * V_s,  d_i = clamp(PWM_i / 20000, -1, 1),
//               V_s = V_supply - V_bridge - R_batt (|i_L| + |i_R|)  (sag optional)
//   armature:   L di/dt = V_i - R i - K_e w_i        (integrated exactly over a substep)
//   sprocket:   J dw_i/dt = eta K_e i - F_i r - tau_f(w_i)
//   friction:   tau_f = [tau_c + (tau_s - tau_c) exp(-|w|/w_s)] sgn(w) + b w, and the
//               sprocket stays stuck while |drive torque| <= tau_s (stiction = PWM dead zone)
//   traction:   F_i = mu (m g / 2) tanh(sigma_i / v_0),  track slip
//               sigma_L = r w_L - (v - w_z B/2),  sigma_R = r w_R - (v + w_z B/2)
// Body (no side slip):
//   m dv/dt     = F_L + F_R - c_rr m g tanh(v / v_0)
//   I_z dw_z/dt = (F_R - F_L) B/2 - M_turn tanh(w_z / w_0),  M_turn = mu_t m g l / 4
// (the skid-steer turning moment makes the effective track separation larger
// than B), pose integrated exactly for constant (v, w_z) over each substep.
// Sensors: quantised incremental encoders, gyro with bias and noise,
// accelerometer, magnetometer with hard/soft-iron distortion.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "ugv/core/pose.h"
#include "ugv/core/rng.h"
#include "ugv/model/kinematics.h"

namespace ugv {

/// One motor + gearbox + track side. Units in the names; all > 0 unless noted.
struct TwinSideParams {
  double resistance_ohm = 2.61;
  double inductance_h = 0.0015;
  double back_emf_v_s_rad = 0.4064;     ///< K_e referred to the sprocket
  double gear_efficiency = 0.47;        ///< eta in (0, 1]
  double inertia_kg_m2 = 0.003;         ///< rotor + gearbox + sprocket + track, at the sprocket
  double coulomb_friction_n_m = 0.085;  ///< tau_c at the sprocket (motor + track drive)
  double stiction_n_m = 0.125;          ///< tau_s >= tau_c
  double stribeck_speed_rad_s = 0.5;    ///< w_s
  double viscous_friction_n_m_s_rad = 0.0005;  ///< b >= 0
};

struct TwinParams {
  // Power and drive.
  double supply_voltage_v = 10.8;
  double bridge_drop_v = 0.2;
  double battery_resistance_ohm = 0.0;  ///< >= 0; > 0 enables battery sag
  double pwm_period_us = 20000.0;
  TwinSideParams left;
  /// The right side is slower at equal PWM (thesis §2.3): less efficient, more drag.
  TwinSideParams right{.gear_efficiency = 0.43,
                       .coulomb_friction_n_m = 0.094,
                       .stiction_n_m = 0.135,
                       .viscous_friction_n_m_s_rad = 0.0006};
  // Geometry and body.
  DiffDriveParams geometry{0.025, 0.18};  ///< sprocket radius r and track separation B
  double mass_kg = 1.6;
  double yaw_inertia_kg_m2 = 0.0132;
  double track_contact_length_m = 0.16;
  double traction_coefficient = 0.6;     ///< mu
  double slip_velocity_m_s = 0.05;       ///< v_0
  double rolling_resistance = 0.03;      ///< c_rr
  double turning_resistance = 0.25;      ///< mu_t
  double turning_smoothing_rad_s = 0.6;  ///< w_0
  bool wheels_lifted = false;            ///< no ground contact (bench test of the drive)
  // Sensors.
  int encoder_counts_per_rev = 360;
  double gyro_noise_rad_s = 0.003;
  double gyro_bias_rad_s = 0.01;
  double gyro_bias_walk_rad_s2 = 0.0002;  ///< bias random-walk density [rad/s/sqrt(s)]
  double accel_noise_m_s2 = 0.05;
  double mag_horizontal_ut = 23.0;
  double mag_vertical_ut = -40.0;
  double mag_north_rad = 0.35;  ///< direction of magnetic north in the world frame
  std::array<double, 3> mag_hard_iron_ut = {11.0, -7.0, 3.0};
  std::array<double, 4> mag_soft_iron = {1.10, 0.07, 0.07, 0.91};  ///< 2x2 row-major, horizontal
  double mag_noise_ut = 0.3;
  // Numerics.
  double integration_dt_s = 0.0005;  ///< internal substep upper bound
};

/// Loads parameters from a YAML file (see config/devastator_twin.yaml); every
/// key is optional, unknown keys are errors.
TwinParams LoadTwinParams(const std::string& path);
/// Writes the parameters as YAML (indented by `indent` spaces), round-trippable
/// through LoadTwinParams; deterministic text.
std::string TwinParamsToYaml(const TwinParams& p, int indent = 0);
/// The bundled default file, config/devastator_twin.yaml in the source tree.
std::string DefaultTwinParamsPath();
/// Throws InputError naming the first parameter out of its range.
void ValidateTwinParams(const TwinParams& p);

struct TwinSensors {
  double time_s = 0.0;
  WheelSpeeds encoder_speed;  ///< count difference over the last Step / dt
  std::int64_t encoder_left_counts = 0;
  std::int64_t encoder_right_counts = 0;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d mag_ut = Eigen::Vector3d::Zero();
};

struct TwinTruth {
  double time_s = 0.0;
  Pose2 pose;
  BodyTwist twist;
  WheelSpeeds wheels;
  double current_left_a = 0.0;
  double current_right_a = 0.0;
  double supply_v = 0.0;
  double gyro_bias_rad_s = 0.0;
  double accel_forward_m_s2 = 0.0;
};

class DevastatorTwin {
 public:
  DevastatorTwin(TwinParams params, std::uint64_t seed);

  void Reset(Pose2 start = {});
  /// Holds the PWM command (µs, signed, clipped to ±period) for dt_s > 0,
  /// integrating with substeps of at most integration_dt_s; then samples the sensors.
  void Step(double pwm_left_us, double pwm_right_us, double dt_s);

  const TwinSensors& sensors() const { return sensors_; }
  const TwinTruth& truth() const { return truth_; }
  const TwinParams& params() const { return params_; }
  /// Heading from the raw (uncalibrated) magnetometer: what a naive reading gives.
  double UncalibratedMagHeading() const;

 private:
  struct SideState {
    double current_a = 0.0;
    double omega_rad_s = 0.0;
    double angle_rad = 0.0;
  };
  void Substep(double h);
  double SideDerivative(const TwinSideParams& sp, const SideState& s, double traction_n) const;
  void SampleSensors(double dt_s);

  TwinParams params_;
  std::uint64_t seed_;
  Rng rng_;
  double duty_left_ = 0.0, duty_right_ = 0.0;
  SideState left_, right_;
  double v_m_s_ = 0.0, omega_z_rad_s_ = 0.0, accel_m_s2_ = 0.0;
  Pose2 pose_;
  std::int64_t time_ns_ = 0;
  double gyro_bias_rad_s_ = 0.0;
  double supply_v_ = 0.0;
  TwinSensors sensors_;
  TwinTruth truth_;
};

}  // namespace ugv
