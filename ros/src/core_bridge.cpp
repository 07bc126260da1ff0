// C++20 side of the seam (see core_bridge.h): direct calls of the core.
#include "core_bridge.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ugv/control/controller.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/guidance/apf.h"
#include "ugv/model/twin_plant.h"
#include "ugv/navigation/ekf.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_navigation.h"
#include "ugv/sim/mission_navigator.h"
#include "ugv/sim/simulator.h"
#include "ugv/sim/stop_reason.h"

namespace ugv_bridge {
namespace {

template <typename F>
auto Translate(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ugv::InputError& e) {
    throw Error(e.what());
  }
}

ugv::Pose2 ToCore(const Pose& p) { return {p.x_m, p.y_m, p.psi_rad}; }
Pose FromCore(const ugv::Pose2& p) { return {p.x_m, p.y_m, p.psi_rad}; }

}  // namespace

double WrapAngle(double a_rad) { return ugv::WrapAngle(a_rad); }

MissionInfo LoadMission(const std::string& name_or_path) {
  const ugv::Mission m = Translate([&] { return ugv::ResolveMission(name_or_path); });
  MissionInfo i;
  i.name = m.name;
  i.start = FromCore(m.start);
  i.goal_x_m = m.goal_m.x;
  i.goal_y_m = m.goal_m.y;
  i.goal_tolerance_m = m.goal_tolerance_m;
  i.sample_time_s = m.sample_time_s;
  i.timeout_s = m.timeout_s;
  for (const ugv::Obstacle& o : m.obstacles)
    i.obstacles.push_back({o.position_m.x, o.position_m.y, o.radius_m});
  return i;
}

// ---- Guidance ---------------------------------------------------------------
struct Guidance::Impl {
  ugv::Mission mission;
  ugv::Vec2 goal;
  ugv::StuckState stuck;
  std::unique_ptr<ugv::Navigator> navigator;
  bool spent = false;  ///< every recovery ran and the robot is stuck again
  double t0_s = -1.0;  ///< the first time: the navigator counts from 0 (stamps are ROS time)

  bool Stuck(const ugv::Pose2& q, double time_s);
  Reference Navigate(const ugv::Pose2& q, double time_s, ugv::Vec2* apf_goal);
};

SettingsFile LoadSettingsFile(const std::string& path) {
  const ugv::GncSettings s = Translate([&] { return ugv::LoadGncSettings(path); });
  return {s.controller, s.controller_settings, s.apf};
}

Guidance::Guidance(const std::string& mission, const std::string& settings_file,
                   const std::string& map, const std::string& planner)
    : impl_(std::make_unique<Impl>()) {
  impl_->mission = Translate([&] {
    ugv::Mission m = ugv::ResolveMission(mission);
    if (!settings_file.empty())
      m = ugv::ApplyGncSettings(m, ugv::LoadGncSettings(settings_file), settings_file);
    if (!planner.empty()) {
      const std::vector<std::string> names = ugv::PlannerNames();
      if (std::find(names.begin(), names.end(), planner) == names.end())
        throw ugv::InputError("~planner '" + planner + "': not one of grid, none");
      m.navigation.planner = planner;
    }
    if (!map.empty()) {
      try {
        m.map = ugv::LoadMapLayer(map);
      } catch (const ugv::InputError& e) {
        throw ugv::InputError(std::string("~map: ") + e.what());
      }
      m.navigation.map = map;
      ugv::ValidateMission(m, "~map " + map + ": mission " + m.name);
    }
    ugv::PrepareNavigation(m);
    return m;
  });
  impl_->goal = impl_->mission.goal_m;
  if (ugv::PlannerEnabled(impl_->mission))
    impl_->navigator = std::make_unique<ugv::Navigator>(impl_->mission);
}
Guidance::~Guidance() = default;

// The mission executor's detection with a planner (Navigator::CheckProgress); stuck for
// good once every recovery has run.
bool Guidance::Impl::Stuck(const ugv::Pose2& q, double time_s) {
  if (!spent)
    spent = navigator->CheckProgress(mission.stuck, stuck, time_s, q) == ugv::StuckVerdict::kStuck;
  return spent;
}

Guidance::Reference Guidance::Impl::Navigate(const ugv::Pose2& q, double time_s,
                                             ugv::Vec2* apf_goal) {
  Reference ref;
  if (Stuck(q, time_s)) {
    ref.stuck = true;
    ref.psi_ref_rad = q.psi_rad;
    const ugv::PlanResult& plan = navigator->plan();
    const auto& n = navigator->recoveries();
    ref.stop_text = (plan.found() ? std::string("no progress along the path")
                                  : ugv::PlanFailureText(plan, navigator->plan_start(), goal)) +
                    "; recoveries run: replan " + std::to_string(n[0]) + ", spin " +
                    std::to_string(n[1]) + ", back-up " + std::to_string(n[2]) + ", wait " +
                    std::to_string(n[3]);
    return ref;
  }
  const ugv::NavigatorCommand cmd = navigator->Step(time_s, q);
  if (cmd.resumed) stuck = ugv::StuckState{};
  ref.recovery = static_cast<int>(cmd.recovery);
  if (cmd.direct) {
    // A recovery: the spin as a heading a quarter turn ahead in its direction, the
    // back-up and the wait as a stop (the references carry no reverse speed).
    const double turn = cmd.output.omega_cmd > 0 ? 1.0 : cmd.output.omega_cmd < 0 ? -1.0 : 0.0;
    ref.psi_ref_rad = ugv::WrapAngle(q.psi_rad + turn * 0.5 * std::numbers::pi);
    return ref;
  }
  *apf_goal = cmd.apf_goal;
  ref.recovery = -1;  // follow the APF towards apf_goal
  return ref;
}

Guidance::Reference Guidance::Compute(const Pose& pose, double time_s) {
  const ugv::Pose2 q = ToCore(pose);
  ugv::Vec2 goal = impl_->goal;
  if (impl_->navigator != nullptr) {
    if (impl_->t0_s < 0.0) impl_->t0_s = time_s;
    const Reference r = impl_->Navigate(q, time_s - impl_->t0_s, &goal);
    if (r.recovery >= 0) return r;
    const ugv::ApfReference a =
        ugv::ComputeApf(impl_->mission.apf, q, goal, impl_->mission.obstacles, false);
    return {a.v_ref_m_s, a.psi_ref_rad, false, false, 0, ""};
  }
  ugv::StuckState next;
  const ugv::StuckVerdict verdict = ugv::StuckStep(impl_->mission.stuck, impl_->stuck, time_s,
                                                   (q.Position() - impl_->goal).Norm(), &next);
  impl_->stuck = next;
  const bool escaping = verdict == ugv::StuckVerdict::kEscaping;
  const ugv::ApfReference r =
      ugv::ComputeApf(impl_->mission.apf, q, impl_->goal, impl_->mission.obstacles, escaping);
  return {r.v_ref_m_s, r.psi_ref_rad, verdict == ugv::StuckVerdict::kStuck, escaping, 0, ""};
}
void Guidance::SetGoal(double x_m, double y_m) { impl_->goal = {x_m, y_m}; }
double Guidance::goal_x_m() const { return impl_->goal.x; }
double Guidance::goal_y_m() const { return impl_->goal.y; }
bool Guidance::planner() const { return impl_->navigator != nullptr; }

bool Guidance::Map(GridMap* out) const {
  if (impl_->mission.map == nullptr || impl_->mission.world == nullptr) return false;
  const ugv::OccupancyGrid& g = impl_->mission.world->costmap.grid;
  out->resolution_m = g.resolution_m;
  out->origin = FromCore(g.origin);
  out->width = g.width;
  out->height = g.height;
  out->data.resize(g.cells.size());
  for (std::size_t i = 0; i < g.cells.size(); ++i)
    out->data[i] = g.cells[i] == ugv::CellState::kOccupied ? 100
                   : g.cells[i] == ugv::CellState::kFree   ? 0
                                                           : -1;
  return true;
}

std::vector<PathPoint> Guidance::Plan() const {
  std::vector<PathPoint> out;
  if (impl_->navigator == nullptr) return out;
  for (const ugv::Vec2& p : impl_->navigator->plan().path) out.push_back({p.x, p.y});
  return out;
}
int Guidance::plans() const {
  return impl_->navigator == nullptr ? 0 : 1 + impl_->navigator->replans();
}

// ---- Controller -------------------------------------------------------------
struct Controller::Impl {
  std::unique_ptr<ugv::Controller> c;
};

Controller::Controller(const std::string& name, const std::map<std::string, double>& settings,
                       double sample_time_s)
    : impl_(std::make_unique<Impl>()) {
  impl_->c = Translate([&] { return ugv::MakeController(name, settings, sample_time_s); });
}
Controller::~Controller() = default;

Controller::Output Controller::Compute(const Input& in) {
  ugv::ControllerInput c;
  c.pose = ToCore(in.pose);
  c.v_m_s = in.v_m_s;
  c.omega_rad_s = in.omega_rad_s;
  c.velocity_world_m_s = {in.vx_world_m_s, in.vy_world_m_s};
  c.v_ref_m_s = in.v_ref_m_s;
  c.psi_ref_rad = in.psi_ref_rad;
  // The laws are not asked about inputs no estimator gives: the motors stop instead.
  if (auto bad = ugv::ImplausibleControllerInput(c)) return {0.0, 0.0, std::move(*bad)};
  const ugv::ControllerOutput out = impl_->c->Compute(c);
  return {out.pwm.left_us, out.pwm.right_us, {}};
}
std::string Controller::name() const { return impl_->c->Name(); }

// ---- Filter -----------------------------------------------------------------
struct Filter::Impl {
  explicit Impl(ugv::EkfParams p) : ekf(std::move(p)) {}
  ugv::Ekf ekf;
};

Filter::Filter(const std::string& config)
    : impl_(std::make_unique<Impl>(Translate([&] {
        return ugv::LoadEkfParams(config.empty() ? ugv::DefaultEkfParamsPath() : config);
      }))) {}
Filter::~Filter() = default;

void Filter::Reset(const Pose& start, double time_s) { impl_->ekf.Reset(ToCore(start), time_s); }
bool Filter::PredictTo(double time_s) {
  const auto late = impl_->ekf.stats().late_measurements;
  impl_->ekf.PredictTo(time_s);
  return impl_->ekf.stats().late_measurements == late;
}
std::string Filter::CorrectTwist(double v_m_s, double omega_rad_s,
                                 const std::array<double, 4>& cov) {
  ugv::TwistMeasurement z;
  z.twist = {v_m_s, omega_rad_s};
  z.covariance << cov[0], cov[1], cov[2], cov[3];
  return ugv::ToString(impl_->ekf.Correct(z).status);
}
std::string Filter::CorrectGyro(double yaw_rate_rad_s, double var) {
  return ugv::ToString(impl_->ekf.Correct(ugv::GyroMeasurement{yaw_rate_rad_s, var}).status);
}
std::string Filter::CorrectHeading(double heading_rad, double var) {
  return ugv::ToString(impl_->ekf.Correct(ugv::HeadingMeasurement{heading_rad, var}).status);
}
Filter::Estimate Filter::Output() const {
  const ugv::OdometryEstimate o = impl_->ekf.Output();
  Estimate e;
  e.pose = FromCore(o.pose);
  e.v_m_s = o.twist.v_m_s;
  e.omega_rad_s = o.twist.omega_rad_s;
  e.pose_covariance = o.pose_covariance;
  e.twist_covariance = o.twist_covariance;
  return e;
}
std::string Filter::StatsLine() const {
  const ugv::EkfStats& s = impl_->ekf.stats();
  return "accepted " + std::to_string(s.accepted) + ", gated " + std::to_string(s.gated) +
         ", non-finite " + std::to_string(s.non_finite) + ", bad variance " +
         std::to_string(s.bad_variance) + ", late " + std::to_string(s.late_measurements);
}

// ---- WheelOdometer ------------------------------------------------------------
struct WheelOdometer::Impl {
  explicit Impl(ugv::EkfParams p, const ugv::Pose2& start)
      : ekf(std::move(p)), odometry(ekf.geometry, start) {}
  ugv::EkfParams ekf;
  ugv::Odometry odometry;
};

WheelOdometer::WheelOdometer(const std::string& ekf_config, const Pose& start)
    : impl_(std::make_unique<Impl>(Translate([&] {
                                     return ugv::LoadEkfParams(ekf_config.empty()
                                                                   ? ugv::DefaultEkfParamsPath()
                                                                   : ekf_config);
                                   }),
                                   ToCore(start))) {}
WheelOdometer::~WheelOdometer() = default;
void WheelOdometer::Reset(const Pose& start) { impl_->odometry.Reset(ToCore(start)); }

WheelOdometer::Output WheelOdometer::Update(double left_rad_s, double right_rad_s, double dt_s) {
  const ugv::WheelSpeeds w{left_rad_s, right_rad_s};
  impl_->odometry.Update(w, dt_s);
  Output o;
  o.pose = FromCore(impl_->odometry.pose());
  o.v_m_s = impl_->odometry.twist().v_m_s;
  o.omega_rad_s = impl_->odometry.twist().omega_rad_s;
  // (v, omega) = J (omega_L, omega_R): the wheel noise model mapped to the twist.
  const ugv::WheelSpeedMeasurement z = ugv::MakeWheelSpeedMeasurement(impl_->ekf.sensors, w);
  const double r = impl_->ekf.geometry.wheel_radius_m, b = impl_->ekf.geometry.track_width_m;
  Eigen::Matrix2d J;
  J << r / 2, r / 2, -r / b, r / b;
  const Eigen::Matrix2d cov =
      J * Eigen::Vector2d(z.left_var_rad2_s2, z.right_var_rad2_s2).asDiagonal() * J.transpose();
  o.twist_cov = {cov(0, 0), cov(0, 1), cov(1, 0), cov(1, 1)};
  return o;
}

SensorVariances EkfSensorVariances(const std::string& ekf_config) {
  const ugv::EkfParams p = Translate([&] {
    return ugv::LoadEkfParams(ekf_config.empty() ? ugv::DefaultEkfParamsPath() : ekf_config);
  });
  return {p.sensors.gyro_rad_s * p.sensors.gyro_rad_s,
          p.sensors.heading_rad * p.sensors.heading_rad};
}

double TwinWheelRadius(const std::string& twin_config) {
  return Translate([&] {
    return ugv::LoadTwinParams(twin_config.empty() ? ugv::DefaultTwinParamsPath() : twin_config)
        .geometry.wheel_radius_m;
  });
}

// ---- Plant ------------------------------------------------------------------
struct Plant::Impl {
  ugv::PlantSpec spec;
  ugv::EkfParams ekf;
  std::unique_ptr<ugv::PlantModel> plant;
  const ugv::TwinPlant* twin = nullptr;
  ugv::Pose2 truth;
  std::unique_ptr<WheelOdometer> odometry;
  ugv::Rng rng{0};
  double ts = 0.1;
};

namespace {
/// Heading from a raw twin magnetometer sample, undoing the twin's own hard
/// and soft iron exactly (an ideal calibration).
double CalibratedHeading(const ugv::TwinParams& p, const Eigen::Vector3d& mag_ut) {
  const auto& s = p.mag_soft_iron;
  Eigen::Matrix2d soft;
  soft << s[0], s[1], s[2], s[3];
  const Eigen::Vector2d m(mag_ut.x() - p.mag_hard_iron_ut[0], mag_ut.y() - p.mag_hard_iron_ut[1]);
  const Eigen::Vector2d b = soft.inverse() * m;
  return ugv::WrapAngle(p.mag_north_rad - std::atan2(b.y(), b.x()));
}
}  // namespace

Plant::Plant(const Config& c) : impl_(std::make_unique<Impl>()) {
  Translate([&] {
    const ugv::Mission mission = ugv::ResolveMission(c.mission);
    impl_->ts = c.sample_time_s > 0.0 ? c.sample_time_s : mission.sample_time_s;
    impl_->spec = ugv::ResolvePlantSpec(c.source);
    if (!c.twin_config.empty()) impl_->spec.twin = ugv::LoadTwinParams(c.twin_config);
    impl_->ekf =
        ugv::LoadEkfParams(c.ekf_config.empty() ? ugv::DefaultEkfParamsPath() : c.ekf_config);
    const auto seed = static_cast<std::uint64_t>(c.seed);
    impl_->rng = ugv::Rng(seed ^ 0x9e3779b97f4a7c15ULL);
    impl_->plant =
        ugv::MakePlant(impl_->spec, ugv::UncertaintySample{}, seed, impl_->ts, mission.start);
    impl_->twin = dynamic_cast<const ugv::TwinPlant*>(impl_->plant.get());
    impl_->truth = mission.start;
    impl_->odometry = std::make_unique<WheelOdometer>(c.ekf_config, FromCore(mission.start));
    return 0;
  });
}
Plant::~Plant() = default;

Plant::Sample Plant::Step(double pwm_left_us, double pwm_right_us) {
  Impl& m = *impl_;
  const ugv::WheelSpeeds w = m.plant->Step({pwm_left_us, pwm_right_us});
  Sample s;
  s.wheel_left_rad_s = w.left_rad_s;
  s.wheel_right_rad_s = w.right_rad_s;
  const ugv::EkfSensorNoise& n = m.ekf.sensors;
  s.gyro_var = n.gyro_rad_s * n.gyro_rad_s;
  s.heading_var = n.heading_rad * n.heading_rad;
  if (m.twin != nullptr) {
    const ugv::DevastatorTwin& twin = m.twin->twin();
    m.truth = twin.truth().pose;
    s.truth_v_m_s = twin.truth().twist.v_m_s;
    s.truth_omega_rad_s = twin.truth().twist.omega_rad_s;
    s.gyro_rad_s = twin.sensors().gyro_rad_s.z();
    s.heading_rad = CalibratedHeading(twin.params(), twin.sensors().mag_ut);
    s.has_mag = true;
    s.mag_ut = {twin.sensors().mag_ut.x(), twin.sensors().mag_ut.y(), twin.sensors().mag_ut.z()};
  } else {
    // An identified model predicts wheel speeds only: nominal kinematics for the
    // pose, and gyro / heading as that truth plus the configured white noise.
    const ugv::BodyTwist t = ugv::WheelsToTwist(m.spec.geometry, w);
    m.truth = ugv::IntegrateUnicycle(m.truth, t, m.ts);
    s.truth_v_m_s = t.v_m_s;
    s.truth_omega_rad_s = t.omega_rad_s;
    s.gyro_rad_s = t.omega_rad_s + n.gyro_rad_s * m.rng.Normal();
    s.heading_rad = ugv::WrapAngle(m.truth.psi_rad + n.heading_rad * m.rng.Normal());
  }
  s.truth = FromCore(m.truth);
  const WheelOdometer::Output o = m.odometry->Update(w.left_rad_s, w.right_rad_s, m.ts);
  s.odom_pose = o.pose;
  s.odom_v_m_s = o.v_m_s;
  s.odom_omega_rad_s = o.omega_rad_s;
  s.odom_twist_cov = o.twist_cov;
  return s;
}
double Plant::sample_time_s() const { return impl_->ts; }
std::string Plant::Describe() const {
  return impl_->spec.IsTwin() ? "digital twin" : impl_->plant->Describe();
}

}  // namespace ugv_bridge
