#pragma once
// The seam between the ROS nodes and the core library.
//
// Debian's ROS 1 message headers do not compile as C++20 (they use
// std::allocator<void>::rebind, removed in C++20) and the core is C++20
// (std::numbers, std::span). So the nodes are C++17 and see the core only
// through this header: plain values in, plain values out, each call a direct
// call of the core function named in its comment (core_bridge.cpp, C++20).
// No GNC is computed on the ROS side.

#include <array>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace ugv_bridge {

/// Bad user input (a parameter, a file): the core's InputError, re-thrown.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Pose {
  double x_m = 0.0, y_m = 0.0, psi_rad = 0.0;
};

double WrapAngle(double a_rad);  ///< ugv::WrapAngle

/// A circular obstacle of a mission (ugv::Obstacle); radius 0 is a point obstacle.
struct Obstacle {
  double x_m = 0.0, y_m = 0.0, radius_m = 0.0;
};

/// ugv::ResolveMission: a built-in name or a mission YAML.
struct MissionInfo {
  std::string name;
  Pose start;
  double goal_x_m = 0.0, goal_y_m = 0.0, goal_tolerance_m = 0.1, sample_time_s = 0.1,
         timeout_s = 60.0;
  std::vector<Obstacle> obstacles;
};
MissionInfo LoadMission(const std::string& name_or_path);

/// A settings file of `ugv tune` (ugv::LoadGncSettings): a controller, its settings, APF values.
struct SettingsFile {
  std::string controller;
  std::map<std::string, double> controller_settings;
  std::map<std::string, double> apf;
};
SettingsFile LoadSettingsFile(const std::string& path);

/// An occupancy grid in nav_msgs/OccupancyGrid's layout: row-major from cell (0, 0),
/// whose lower-left corner is at `origin`; 100 occupied, 0 free, -1 unknown.
struct GridMap {
  double resolution_m = 0.0;
  Pose origin;
  int width = 0, height = 0;
  std::vector<signed char> data;
};

struct PathPoint {
  double x_m = 0.0, y_m = 0.0;
};

/// APF guidance of a mission: ugv::StuckStep + ugv::ComputeApf; `settings_file` (optional)
/// overrides the mission's APF values (ugv::ApplyGncSettings). With the global planner
/// (`planner` "grid", or a map and no "none"; "" keeps the mission's planner: key; `map`
/// a map_server YAML, "" keeps the mission's map: key): the APF attracts to the carrot on
/// the plan (ugv::Navigator), stuck detection runs along the path, and a stuck robot runs
/// the navigator's recoveries (replan; spin as a heading reference; back-up and wait as a
/// stop), each ending in a replan; when all are spent the references stop the robot.
class Guidance {
 public:
  explicit Guidance(const std::string& mission, const std::string& settings_file = "",
                    const std::string& map = "", const std::string& planner = "");
  ~Guidance();
  struct Reference {
    double v_ref_m_s = 0.0, psi_ref_rad = 0.0;
    bool stuck = false, escaping = false;
    int recovery = 0;       ///< 0 none, 1 replan, 2 spin, 3 back-up, 4 wait
    std::string stop_text;  ///< stuck with a planner: why (no path, recoveries spent)
  };
  Reference Compute(const Pose& pose, double time_s);
  void SetGoal(double x_m, double y_m);
  double goal_x_m() const;
  double goal_y_m() const;
  /// The global planner runs.
  bool planner() const;
  /// The mission's map (its map file's cells plus the mission's circles); false without one.
  bool Map(GridMap* out) const;
  /// The current plan (from the start, or the last replan); empty when none was found.
  std::vector<PathPoint> Plan() const;
  /// Plans made so far (1 + replans): a new value is a new plan.
  int plans() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A controller by name: ugv::MakeController + Controller::Compute.
class Controller {
 public:
  Controller(const std::string& name, const std::map<std::string, double>& settings,
             double sample_time_s);
  ~Controller();
  struct Input {
    Pose pose;
    double v_m_s = 0.0, omega_rad_s = 0.0;          ///< body-frame twist
    double vx_world_m_s = 0.0, vy_world_m_s = 0.0;  ///< world-frame velocity
    double v_ref_m_s = 0.0, psi_ref_rad = 0.0;
  };
  struct Output {
    double pwm_left_us = 0.0, pwm_right_us = 0.0;
    /// Why the input was refused (ugv::ImplausibleControllerInput: a field no
    /// estimator gives, e.g. NaN); the PWM is then 0. Empty when computed.
    std::string implausible;
  };
  Output Compute(const Input& in);
  std::string name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The EKF: ugv::Ekf with its YAML configuration (ugv::LoadEkfParams).
class Filter {
 public:
  /// `config` empty: the bundled config/ekf.yaml.
  explicit Filter(const std::string& config);
  ~Filter();
  void Reset(const Pose& start, double time_s);
  /// Predicts to time_s; returns false for a late (earlier) time.
  bool PredictTo(double time_s);
  /// Each returns the correction status name ("accepted", "gated", "non-finite", "bad-variance").
  std::string CorrectTwist(double v_m_s, double omega_rad_s,
                           const std::array<double, 4>& cov_v_omega);
  std::string CorrectGyro(double yaw_rate_rad_s, double var);
  std::string CorrectHeading(double heading_rad, double var);
  struct Estimate {
    Pose pose;
    double v_m_s = 0.0, omega_rad_s = 0.0;
    std::array<double, 36> pose_covariance{}, twist_covariance{};  ///< nav_msgs layout
  };
  Estimate Output() const;
  std::string StatsLine() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Wheel odometry as the EKF takes it (the same code for plant_node and
/// mavlink_bridge_node): wheel speeds -> body twist through the EKF config's
/// effective geometry (ugv::WheelsToTwist, eq. 2.2), its covariance
/// J diag(var_L, var_R) J^T with J = [r/2 r/2; -r/b r/b] and the per-wheel
/// variances of ugv::MakeWheelSpeedMeasurement, and the dead-reckoned pose
/// (ugv::Odometry).
class WheelOdometer {
 public:
  /// `ekf_config` empty: the bundled config/ekf.yaml.
  WheelOdometer(const std::string& ekf_config, const Pose& start);
  ~WheelOdometer();
  struct Output {
    Pose pose;
    double v_m_s = 0.0, omega_rad_s = 0.0;
    std::array<double, 4> twist_cov{};  ///< (v, omega) 2x2 row-major
  };
  /// Advances by dt_s with the wheel speeds measured over that step.
  Output Update(double left_rad_s, double right_rad_s, double dt_s);
  void Reset(const Pose& start);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The EKF config's measurement variances for a driver to attach to its
/// messages (sensors.gyro_rad_s^2, sensors.heading_rad^2; ugv::LoadEkfParams).
struct SensorVariances {
  double gyro_rad2_s2 = 0.0, heading_rad2 = 0.0;
};
SensorVariances EkfSensorVariances(const std::string& ekf_config);

/// Sprocket radius r [m] of a twin parameter file (ugv::LoadTwinParams; empty:
/// config/devastator_twin.yaml): the radius the firmware's WHEEL_DISTANCE uses.
double TwinWheelRadius(const std::string& twin_config);

/// The robot in simulation: ugv::MakePlant (twin or model file) plus the
/// sensor outputs a driver would publish.
class Plant {
 public:
  struct Config {
    std::string source = "twin";   ///< "twin" or a model file
    std::string twin_config;       ///< empty: config/devastator_twin.yaml
    std::string ekf_config;        ///< effective geometry and sensor sigmas; empty: config/ekf.yaml
    std::string mission = "real";  ///< start pose and sample time
    double sample_time_s = 0.0;    ///< <= 0: the mission's
    int seed = 1;
  };
  struct Sample {
    double wheel_left_rad_s = 0.0, wheel_right_rad_s = 0.0;
    Pose odom_pose;  ///< wheel odometry (effective geometry)
    double odom_v_m_s = 0.0, odom_omega_rad_s = 0.0;
    std::array<double, 4> odom_twist_cov{};  ///< (v, omega) 2x2 row-major
    double gyro_rad_s = 0.0, gyro_var = 0.0;
    double heading_rad = 0.0, heading_var = 0.0;  ///< calibrated magnetometer heading
    bool has_mag = false;
    std::array<double, 3> mag_ut{};
    Pose truth;
    double truth_v_m_s = 0.0, truth_omega_rad_s = 0.0;
  };
  explicit Plant(const Config& c);
  ~Plant();
  Sample Step(double pwm_left_us, double pwm_right_us);
  double sample_time_s() const;
  std::string Describe() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ugv_bridge
