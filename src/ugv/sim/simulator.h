#pragma once
// Closed-loop simulator (docs/simulation.md): plant + odometry navigation + APF
// guidance + a controller, all at the mission's sample time (Ts = 0.1 s by default).
//
// One step k (t_k = k Ts):
//   1. navigation: the pose q_k and twist (v, omega) of the navigation estimate
//      (sim/navigation_estimate.h): odometry from the wheel speeds measured over
//      [t_{k-1}, t_k] (nominal geometry r, B), or with the planner the EKF fed with those
//      wheel speeds, the gyro and the magnetometer heading;
//   2. end conditions: goal (navigation within tolerance), collision (true
//      robot centre closer than collision_radius_m to an obstacle surface),
//      stuck (StuckDetector), timeout;
//   3. guidance: (V_d, psi_d) = APF(q_k), vortex field while escaping;
//   4. control: PWM_k = controller(q_k, v, omega, V_d, psi_d);
//   5. plant: wheel speeds over [t_k, t_{k+1}] with PWM_k held (zero-order hold).
// The true pose is the twin's ground truth, or for an identified plant the
// nominal kinematics with the sampled slip (equal to odometry when nominal).
// Metrics are measured on the true pose.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ugv/control/controller.h"
#include "ugv/model/kinematics.h"
#include "ugv/model/plant.h"
#include "ugv/model/twin.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_executor.h"
#include "ugv/sim/navigation_estimate.h"
#include "ugv/sim/sim_types.h"
#include "ugv/sim/uncertainty.h"

namespace ugv {

/// Which plant to simulate: the twin or an identified model file (JSON).
struct PlantSpec {
  std::string source = "twin";  ///< "twin" or a model file path
  TwinParams twin;              ///< used when source == "twin"
  DiffDriveParams geometry{0.025,
                           0.18};  ///< nominal r, B for odometry (config/devastator_twin.yaml)
  /// For a model file: makes a fresh instance of the model loaded once by
  /// ResolvePlantSpec (safe to call from several threads).
  std::function<std::unique_ptr<PlantModel>()> make_model;
  bool IsTwin() const { return source == "twin"; }
};

/// The bundled identified model (data/models/devastator_narx_thesis.json in the source tree).
std::string DefaultModelPath();
/// The default plant: the bundled NARX model (the twin if that file is missing).
PlantSpec DefaultPlantSpec();
/// "twin" or a model file path; twin parameters and geometry from config/devastator_twin.yaml.
PlantSpec ResolvePlantSpec(const std::string& source);

/// The twin's dead zone per side [us]: the PWM at which a stalled track's motor torque
/// eta K_e (d V_s / R) reaches its stiction tau_s, d = tau_s R / (eta K_e V_s) of the PWM
/// period, V_s = supply - bridge drop (docs/twin.md). The band the simulator uses to
/// explain a stuck end, on the twin and (as the robot's configuration) on identified plants.
PwmCommand TwinDeadZoneUs(const TwinParams& p);

/// A plant instance for one run (the twin gets `seed` for its noise and starts
/// at `start`). Throws InputError when a model file cannot be loaded or its
/// sample time differs from `sample_time_s`.
std::unique_ptr<PlantModel> MakePlant(const PlantSpec& spec, const UncertaintySample& u,
                                      std::uint64_t seed, double sample_time_s, const Pose2& start);

struct SimOptions {
  /// Resolved against the mission (MissionController) by RunMission(mission, options).
  std::string controller = "smc";
  PlantSpec plant;
  UncertaintySample uncertainty;  ///< nominal by default
  std::uint64_t seed = 1;         ///< plant noise and sensor noise
  bool record = true;             ///< keep the time series
};

struct SimResult {
  SimMetrics metrics;
  std::vector<SimSample> trace;
  std::string plant_description;
  std::string controller;
  /// With a planner: the plan from the start (empty when there was none); the trace then
  /// has the columns recovery, carrot_x_m, carrot_y_m.
  std::vector<Vec2> planned_path;
  /// Frees the time series (its memory too), keeping the metrics: a mission set
  /// reports each run, then needs only its numbers.
  void ReleaseTrace() { std::vector<SimSample>().swap(trace); }
};

/// The loop as an object, for stepping (benchmarks, tests); RunMission drives it.
class ClosedLoopSim {
 public:
  /// Takes ownership of the plant and the controller; resets both.
  ClosedLoopSim(const Mission& mission, std::unique_ptr<PlantModel> plant,
                std::unique_ptr<Controller> controller, const DiffDriveParams& geometry,
                const UncertaintySample& uncertainty, std::uint64_t seed);
  /// Back to the mission start (plant, controller, navigation, metrics).
  void Reset();
  /// One step; returns the termination state after it (kRunning to continue).
  Termination Step(SimSample* sample);
  const SimMetrics& metrics() const { return executor_.metrics(); }
  const Pose2& truth() const { return truth_; }
  Pose2 nav() const { return estimate_.pose(); }
  const NavigationEstimate& estimate() const { return estimate_; }
  const PlantModel& plant() const { return *plant_; }
  const MissionExecutor& executor() const { return executor_; }
  /// The PWM dead band in command units for explaining a stuck end (MissionExecutor).
  void SetDeadZone(PwmCommand band_us) { executor_.SetDeadZone(band_us); }

 private:
  Pose2 TruthAfter(WheelSpeeds true_wheels) const;

  Mission mission_;
  std::unique_ptr<PlantModel> plant_;
  MissionExecutor executor_;  ///< guidance, control, end conditions, metrics
  DiffDriveParams geometry_;
  UncertaintySample u_;
  std::uint64_t seed_;
  Rng noise_;
  NavigationEstimate estimate_;
  SyntheticAttitude attitude_;            ///< gyro and magnetometer of an identified plant
  std::unique_ptr<RangeSensor> scanner_;  ///< when ScannerActive(mission)
  std::vector<Obstacle> seen_;            ///< what the scanner sees: every circle
  Pose2 truth_;
  const DevastatorTwin* twin_ = nullptr;  ///< ground truth source when the plant is the twin
  WheelSpeeds last_wheels_;
  int k_ = 0;
};

/// Runs a mission to its end. Unless the mission sets stuck.dead_zone_us, the dead band
/// for explaining a stuck end is TwinDeadZoneUs of the plant's twin configuration (with
/// the run's uncertainty: the twin's friction, or an identified plant's extra dead band),
/// divided by the run's motor gains. The controller is options.controller as the mission
/// configures it (MissionController).
SimResult RunMission(const Mission& mission, const SimOptions& options);
/// The same with the controller given, resolved (options.controller is not used).
SimResult RunMission(const Mission& mission, const ControllerConfig& controller,
                     const SimOptions& options);

/// Writes the time series as CSV (one row per sample; columns in the file header).
void WriteTrace(const std::string& path, const SimResult& result);

}  // namespace ugv
