#include "ugv/sim/simulator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/model/twin_plant.h"
#include "ugv/sim/mission_executor.h"
#include "ugv/sysid/model_file.h"

namespace ugv {
namespace {

double DeadBand(double u, double dz) { return std::fabs(u) < dz ? 0.0 : u; }

}  // namespace

std::string DefaultModelPath() {
  return std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json";
}

PlantSpec DefaultPlantSpec() {
  if (std::filesystem::exists(DefaultModelPath())) return ResolvePlantSpec(DefaultModelPath());
  return ResolvePlantSpec("twin");
}

PlantSpec ResolvePlantSpec(const std::string& source) {
  PlantSpec spec;
  spec.source = source;
  spec.twin = LoadTwinParams(DefaultTwinParamsPath());
  spec.geometry = spec.twin.geometry;
  if (!spec.IsTwin()) {
    if (!std::filesystem::exists(source))
      throw InputError(fmt::format(
          "plant model file {}: not found (a plant is a model file or 'twin')", source));
    spec.make_model = LoadPlantModelFactory(source);
  }
  return spec;
}

PwmCommand TwinDeadZoneUs(const TwinParams& p) {
  const double supply_v = p.supply_voltage_v - p.bridge_drop_v;
  auto side = [&](const TwinSideParams& s) {
    return p.pwm_period_us * s.stiction_n_m * s.resistance_ohm /
           (s.gear_efficiency * s.back_emf_v_s_rad * supply_v);
  };
  return {side(p.left), side(p.right)};
}

std::unique_ptr<PlantModel> MakePlant(const PlantSpec& spec, const UncertaintySample& u,
                                      std::uint64_t seed, double sample_time_s,
                                      const Pose2& start) {
  if (spec.IsTwin())
    return std::make_unique<TwinPlant>(ApplyToTwin(spec.twin, u), seed, sample_time_s, start);
  UGV_DEMAND(spec.make_model);  // set by ResolvePlantSpec
  std::unique_ptr<PlantModel> plant = spec.make_model();
  if (std::fabs(plant->sample_time_s() - sample_time_s) > 1e-9)
    throw InputError(fmt::format("{}: model sample time {} s differs from the mission's {} s",
                                 spec.source, plant->sample_time_s(), sample_time_s));
  return plant;
}

const char* TerminationName(Termination t) {
  switch (t) {
    case Termination::kRunning:
      return "running";
    case Termination::kGoal:
      return "goal";
    case Termination::kCollision:
      return "collision";
    case Termination::kTimeout:
      return "timeout";
    case Termination::kStuck:
      return "stuck";
    case Termination::kPlantFault:
      return "plant-fault";
  }
  return "?";
}

ClosedLoopSim::ClosedLoopSim(const Mission& mission, std::unique_ptr<PlantModel> plant,
                             std::unique_ptr<Controller> controller,
                             const DiffDriveParams& geometry, const UncertaintySample& uncertainty,
                             std::uint64_t seed)
    : mission_(mission),
      plant_(std::move(plant)),
      executor_(mission, std::move(controller)),
      geometry_(geometry),
      u_(uncertainty),
      seed_(seed),
      noise_(seed),
      estimate_(MissionEstimate(mission), geometry,
                SimEkfParams(dynamic_cast<const TwinPlant*>(plant_.get()) != nullptr
                                 ? std::nullopt
                                 : std::optional<DiffDriveParams>(geometry)),
                mission.start),
      attitude_(SimSensorTwinParams(), seed ^ 0x6a09e667f3bcc909ULL) {
  UGV_DEMAND(plant_ != nullptr);
  if (const auto* tp = dynamic_cast<const TwinPlant*>(plant_.get())) twin_ = &tp->twin();
  if (ScannerActive(mission_)) {
    scanner_ = std::make_unique<RangeSensor>(mission_.scanner, seed ^ 0xbb67ae8584caa73bULL);
    seen_ = mission_.obstacles;
    seen_.insert(seen_.end(), mission_.unmapped_obstacles.begin(),
                 mission_.unmapped_obstacles.end());
  }
  Reset();
}

void ClosedLoopSim::Reset() {
  plant_->Reset();
  executor_.Reset();
  // An independent stream for sensor noise, so the twin's own noise (seeded by `seed`) is not
  // correlated with it.
  noise_ = Rng(seed_ ^ 0x9e3779b97f4a7c15ULL);
  estimate_.Reset(mission_.start);
  attitude_.Reset();
  if (scanner_ != nullptr) scanner_->Reset();
  truth_ = mission_.start;
  last_wheels_ = {};
  k_ = 0;
}

Pose2 ClosedLoopSim::TruthAfter(WheelSpeeds w) const {
  if (twin_ != nullptr) return twin_->truth().pose;
  // Ground contact of an identified plant: slip and an effective track width.
  const WheelSpeeds moved{w.left_rad_s * (1.0 - u_.slip), w.right_rad_s * (1.0 - u_.slip)};
  const DiffDriveParams effective{geometry_.wheel_radius_m,
                                  geometry_.track_width_m * u_.track_width_scale};
  return IntegrateUnicycle(truth_, WheelsToTwist(effective, moved), mission_.sample_time_s);
}

Termination ClosedLoopSim::Step(SimSample* sample) {
  const double ts = mission_.sample_time_s;
  ExecutorMeasurement m;
  m.t_s = k_ * ts;
  m.nav = estimate_.pose();
  m.twist = estimate_.twist();
  m.truth = truth_;
  m.wheels = last_wheels_;
  if (scanner_ != nullptr) m.scan = &scanner_->Scan(truth_, seen_, mission_.map.get());
  SimSample s;
  const Termination end = executor_.Step(m, &s);
  if (sample != nullptr) *sample = s;
  if (end != Termination::kRunning) return end;

  // The motors see the command through the uncertain gain (and, for an identified plant, a dead
  // band).
  const ControllerOutput& c = s.control;
  const double dz = twin_ != nullptr ? 0.0 : u_.dead_zone_us;
  const PwmCommand applied{
      DeadBand(std::clamp(c.pwm.left_us * u_.gain_left, -20000.0, 20000.0), dz),
      DeadBand(std::clamp(c.pwm.right_us * u_.gain_right, -20000.0, 20000.0), dz)};
  const WheelSpeeds wheels = plant_->Step(applied);
  if (!std::isfinite(wheels.left_rad_s) || !std::isfinite(wheels.right_rad_s)) {
    executor_.Fault(m);
    return Termination::kPlantFault;
  }
  const Pose2 before = truth_;
  truth_ = TruthAfter(wheels);
  WheelSpeeds measured = wheels;
  if (u_.wheel_speed_noise_rad_s > 0) {
    measured.left_rad_s += noise_.Normal(0.0, u_.wheel_speed_noise_rad_s);
    measured.right_rad_s += noise_.Normal(0.0, u_.wheel_speed_noise_rad_s);
  }
  AttitudeSample attitude;
  if (estimate_.kind() == EstimateKind::kEkf)
    attitude = twin_ != nullptr ? TwinAttitude(*twin_)
                                : attitude_.Sample(before.psi_rad, truth_.psi_rad, ts);
  estimate_.Update(measured, attitude, ts);
  last_wheels_ = measured;
  ++k_;
  return Termination::kRunning;
}

SimResult RunMission(const Mission& mission, const SimOptions& options) {
  return RunMission(mission, MissionController(mission, options.controller), options);
}

SimResult RunMission(const Mission& mission, const ControllerConfig& config,
                     const SimOptions& options) {
  auto controller = MakeController(config);
  auto plant = MakePlant(options.plant, options.uncertainty, options.seed, mission.sample_time_s,
                         mission.start);
  SimResult result;
  result.plant_description = options.plant.IsTwin()
                                 ? "twin"
                                 : std::filesystem::path(options.plant.source).filename().string();
  result.controller = config.controller;
  ClosedLoopSim sim(mission, std::move(plant), std::move(controller), options.plant.geometry,
                    options.uncertainty, options.seed);
  if (mission.stuck.dead_zone_us < 0) {
    const UncertaintySample& u = options.uncertainty;
    PwmCommand band = TwinDeadZoneUs(options.plant.IsTwin() ? ApplyToTwin(options.plant.twin, u)
                                                            : options.plant.twin);
    if (!options.plant.IsTwin())
      band = {band.left_us + u.dead_zone_us, band.right_us + u.dead_zone_us};
    sim.SetDeadZone({band.left_us / u.gain_left, band.right_us / u.gain_right});
  }
  const int max_steps = static_cast<int>(std::ceil(mission.timeout_s / mission.sample_time_s)) + 2;
  if (options.record) result.trace.reserve(static_cast<std::size_t>(max_steps));
  SimSample s;
  Termination t = Termination::kRunning;
  while (t == Termination::kRunning) {
    t = sim.Step(&s);
    if (options.record) result.trace.push_back(s);
  }
  result.metrics = sim.metrics();
  if (sim.executor().navigator() != nullptr && sim.executor().mission().world->initial.found())
    result.planned_path = sim.executor().mission().world->initial.path;
  return result;
}

void WriteTrace(const std::string& path, const SimResult& r) {
  std::vector<std::string> header = {"t_s",
                                     "x_m",
                                     "y_m",
                                     "psi_rad",
                                     "x_nav_m",
                                     "y_nav_m",
                                     "psi_nav_rad",
                                     "v_m_s",
                                     "omega_rad_s",
                                     "v_ref_m_s",
                                     "psi_ref_rad",
                                     "x_d_m",
                                     "y_d_m",
                                     "v_cmd",
                                     "omega_cmd",
                                     "pwm_left_us",
                                     "pwm_right_us",
                                     "omega_left_rad_s",
                                     "omega_right_rad_s",
                                     "x_e_m",
                                     "y_e_m",
                                     "psi_e_rad",
                                     "s1",
                                     "s2",
                                     "saturated",
                                     "cross_track_m",
                                     "clearance_m",
                                     "escaping"};
  const std::size_t base = header.size();
  if (r.metrics.planner) header.insert(header.end(), {"recovery", "carrot_x_m", "carrot_y_m"});
  std::vector<std::vector<double>> cols(header.size());
  for (auto& c : cols) c.reserve(r.trace.size());
  for (const SimSample& s : r.trace) {
    const ControllerDiagnostics& d = s.control.diag;
    const double row[] = {s.t_s,
                          s.truth.x_m,
                          s.truth.y_m,
                          s.truth.psi_rad,
                          s.nav.x_m,
                          s.nav.y_m,
                          s.nav.psi_rad,
                          s.v_m_s,
                          s.omega_rad_s,
                          s.v_ref_m_s,
                          s.psi_ref_rad,
                          s.tracking_point_m.x,
                          s.tracking_point_m.y,
                          s.control.v_cmd,
                          s.control.omega_cmd,
                          s.control.pwm.left_us,
                          s.control.pwm.right_us,
                          s.wheels.left_rad_s,
                          s.wheels.right_rad_s,
                          d.x_e_m,
                          d.y_e_m,
                          d.psi_e_rad,
                          d.s1,
                          d.s2,
                          d.Saturated() ? 1.0 : 0.0,
                          s.cross_track_m,
                          std::isfinite(s.clearance_m) ? s.clearance_m : -1.0,
                          s.escaping ? 1.0 : 0.0};
    for (std::size_t i = 0; i < base; ++i) cols[i].push_back(row[i]);
    if (r.metrics.planner) {
      cols[base].push_back(s.recovery);
      cols[base + 1].push_back(s.carrot_m.x);
      cols[base + 2].push_back(s.carrot_m.y);
    }
  }
  WriteCsv(path, header, cols);
}

}  // namespace ugv
