#include "ugv/model/twin.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "ugv/core/error.h"
#if !defined(UGV_BARE_METAL)  // the microcontroller image uses the compiled-in defaults
#include "ugv/core/yaml_io.h"
#endif

namespace ugv {
namespace {

constexpr double kGravity_m_s2 = 9.80665;

// One parameter as seen by the YAML reader and writer.
struct ParamRef {
  const char* group;  // "" for top level
  const char* key;
  double* value;
  double min;  // inclusive bounds for validation
  double max;
};

std::vector<ParamRef> ParamTable(TwinParams& p) {
  std::vector<ParamRef> t = {
      {"power", "supply_voltage_v", &p.supply_voltage_v, 0.5, 48.0},
      {"power", "bridge_drop_v", &p.bridge_drop_v, 0.0, 5.0},
      {"power", "battery_resistance_ohm", &p.battery_resistance_ohm, 0.0, 10.0},
      {"power", "pwm_period_us", &p.pwm_period_us, 1.0, 1e6},
      {"body", "wheel_radius_m", &p.geometry.wheel_radius_m, 1e-3, 1.0},
      {"body", "track_width_m", &p.geometry.track_width_m, 1e-3, 5.0},
      {"body", "mass_kg", &p.mass_kg, 1e-3, 1e3},
      {"body", "yaw_inertia_kg_m2", &p.yaw_inertia_kg_m2, 1e-6, 1e3},
      {"body", "track_contact_length_m", &p.track_contact_length_m, 0.0, 5.0},
      {"ground", "traction_coefficient", &p.traction_coefficient, 1e-3, 5.0},
      {"ground", "slip_velocity_m_s", &p.slip_velocity_m_s, 1e-4, 10.0},
      {"ground", "rolling_resistance", &p.rolling_resistance, 0.0, 1.0},
      {"ground", "turning_resistance", &p.turning_resistance, 0.0, 5.0},
      {"ground", "turning_smoothing_rad_s", &p.turning_smoothing_rad_s, 1e-4, 10.0},
      {"sensors", "gyro_noise_rad_s", &p.gyro_noise_rad_s, 0.0, 10.0},
      {"sensors", "gyro_bias_rad_s", &p.gyro_bias_rad_s, -10.0, 10.0},
      {"sensors", "gyro_bias_walk_rad_s2", &p.gyro_bias_walk_rad_s2, 0.0, 1.0},
      {"sensors", "accel_noise_m_s2", &p.accel_noise_m_s2, 0.0, 100.0},
      {"sensors", "mag_horizontal_ut", &p.mag_horizontal_ut, 0.1, 1000.0},
      {"sensors", "mag_vertical_ut", &p.mag_vertical_ut, -1000.0, 1000.0},
      {"sensors", "mag_north_rad", &p.mag_north_rad, -kPi, kPi},
      {"sensors", "mag_noise_ut", &p.mag_noise_ut, 0.0, 100.0},
      {"numerics", "integration_dt_s", &p.integration_dt_s, 1e-6, 0.01},
  };
  for (int i = 0; i < 3; ++i) {
    static const char* names[] = {"mag_hard_iron_x_ut", "mag_hard_iron_y_ut", "mag_hard_iron_z_ut"};
    t.push_back({"sensors", names[i], &p.mag_hard_iron_ut[i], -1000.0, 1000.0});
  }
  for (int i = 0; i < 4; ++i) {
    static const char* names[] = {"mag_soft_iron_xx", "mag_soft_iron_xy", "mag_soft_iron_yx",
                                  "mag_soft_iron_yy"};
    t.push_back({"sensors", names[i], &p.mag_soft_iron[i], -10.0, 10.0});
  }
  for (auto [group, side] :
       {std::pair<const char*, TwinSideParams*>{"left", &p.left}, {"right", &p.right}}) {
    t.push_back({group, "resistance_ohm", &side->resistance_ohm, 1e-3, 1e3});
    t.push_back({group, "inductance_h", &side->inductance_h, 1e-6, 10.0});
    t.push_back({group, "back_emf_v_s_rad", &side->back_emf_v_s_rad, 1e-4, 100.0});
    t.push_back({group, "gear_efficiency", &side->gear_efficiency, 1e-3, 1.0});
    t.push_back({group, "inertia_kg_m2", &side->inertia_kg_m2, 1e-7, 100.0});
    t.push_back({group, "coulomb_friction_n_m", &side->coulomb_friction_n_m, 0.0, 100.0});
    t.push_back({group, "stiction_n_m", &side->stiction_n_m, 0.0, 100.0});
    t.push_back({group, "stribeck_speed_rad_s", &side->stribeck_speed_rad_s, 1e-4, 100.0});
    t.push_back(
        {group, "viscous_friction_n_m_s_rad", &side->viscous_friction_n_m_s_rad, 0.0, 100.0});
  }
  return t;
}

const char* const kGroups[] = {"power", "left", "right", "body", "ground", "sensors", "numerics"};

}  // namespace

void ValidateTwinParams(const TwinParams& p_in) {
  TwinParams p = p_in;
  for (const ParamRef& r : ParamTable(p)) {
    if (!std::isfinite(*r.value) || *r.value < r.min || *r.value > r.max)
      RaiseInputError(fmt::format("twin parameter {}.{} = {} is outside [{}, {}]", r.group, r.key,
                                  *r.value, r.min, r.max));
  }
  for (const TwinSideParams* s : {&p.left, &p.right}) {
    if (s->stiction_n_m < s->coulomb_friction_n_m)
      RaiseInputError("twin parameter stiction_n_m must be >= coulomb_friction_n_m");
  }
  if (p.encoder_counts_per_rev < 1)
    RaiseInputError("twin parameter sensors.encoder_counts_per_rev must be >= 1");
}

#if !defined(UGV_BARE_METAL)
TwinParams LoadTwinParams(const std::string& path) {
  YamlMap root(LoadYamlFile(path), path);
  TwinParams p;
  root.Integer("version", 1);
  root.String("name", "");
  for (const char* group : kGroups) {
    if (!root.Has(group)) continue;  // an absent group keeps its defaults
    YamlMap g = root.Map(group);
    for (const ParamRef& r : ParamTable(p)) {
      if (std::string(r.group) == group) *r.value = g.Number(r.key, *r.value);
    }
    if (std::string(group) == "sensors")
      p.encoder_counts_per_rev = g.Integer("encoder_counts_per_rev", p.encoder_counts_per_rev);
    if (std::string(group) == "body") p.wheels_lifted = g.Boolean("wheels_lifted", p.wheels_lifted);
    g.RejectUnknownKeys();
  }
  root.RejectUnknownKeys();
  try {
    ValidateTwinParams(p);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: {}", path, e.what()));
  }
  return p;
}

std::string TwinParamsToYaml(const TwinParams& p_in, int indent) {
  TwinParams p = p_in;
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::string out;
  auto table = ParamTable(p);
  for (const char* group : kGroups) {
    out += fmt::format("{}{}:\n", pad, group);
    for (const ParamRef& r : table) {
      if (std::string(r.group) == group)
        out += fmt::format("{}  {}: {}\n", pad, r.key, FormatDouble(*r.value));
    }
    if (std::string(group) == "sensors")
      out += fmt::format("{}  encoder_counts_per_rev: {}\n", pad, p.encoder_counts_per_rev);
    if (std::string(group) == "body")
      out += fmt::format("{}  wheels_lifted: {}\n", pad, p.wheels_lifted ? "true" : "false");
  }
  return out;
}

std::string DefaultTwinParamsPath() {
  return std::string(UGV_SOURCE_DIR) + "/config/devastator_twin.yaml";
}
#endif

DevastatorTwin::DevastatorTwin(TwinParams params, std::uint64_t seed)
    : params_(std::move(params)), seed_(seed), rng_(seed) {
  ValidateTwinParams(params_);
  Reset();
}

void DevastatorTwin::Reset(Pose2 start) {
  rng_ = Rng(seed_);
  duty_left_ = duty_right_ = 0.0;
  left_ = right_ = SideState{};
  v_m_s_ = omega_z_rad_s_ = accel_m_s2_ = 0.0;
  pose_ = start;
  time_ns_ = 0;
  gyro_bias_rad_s_ = params_.gyro_bias_rad_s;
  supply_v_ = params_.supply_voltage_v - params_.bridge_drop_v;
  sensors_ = TwinSensors{};
  truth_ = TwinTruth{};
  truth_.pose = start;
  SampleSensors(0.0);
}

void DevastatorTwin::Step(double pwm_left_us, double pwm_right_us, double dt_s) {
  UGV_DEMAND(dt_s > 0.0 && std::isfinite(dt_s));
  const double period = params_.pwm_period_us;
  // A non-finite command is treated as 0: the H-bridge never sees garbage.
  auto duty = [period](double pwm) {
    return std::isfinite(pwm) ? std::clamp(pwm / period, -1.0, 1.0) : 0.0;
  };
  duty_left_ = duty(pwm_left_us);
  duty_right_ = duty(pwm_right_us);
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / params_.integration_dt_s - 1e-9)));
  const double h = dt_s / n;
  const double v_before = v_m_s_;
  for (int i = 0; i < n; ++i) Substep(h);
  accel_m_s2_ = (v_m_s_ - v_before) / dt_s;
  time_ns_ += std::llround(dt_s * 1e9);  // integer time: no drift from summing dt
  gyro_bias_rad_s_ += params_.gyro_bias_walk_rad_s2 * std::sqrt(dt_s) * rng_.Normal();
  SampleSensors(dt_s);
}

// Advances the armature current exactly and returns the sprocket's angular
// acceleration, applying stiction (the sprocket is held while the drive
// torque cannot overcome tau_s).
double DevastatorTwin::SideDerivative(const TwinSideParams& sp, const SideState& s,
                                      double traction_n) const {
  const double drive = sp.gear_efficiency * sp.back_emf_v_s_rad * s.current_a -
                       traction_n * params_.geometry.wheel_radius_m;
  const double w = s.omega_rad_s;
  if (std::abs(w) < 1e-6) {
    if (std::abs(drive) <= sp.stiction_n_m) return 0.0;
    const double fric = sp.stiction_n_m * (drive > 0 ? 1.0 : -1.0);
    return (drive - fric) / sp.inertia_kg_m2;
  }
  const double sgn = w > 0 ? 1.0 : -1.0;
  const double coulomb =
      sp.coulomb_friction_n_m + (sp.stiction_n_m - sp.coulomb_friction_n_m) *
                                    std::exp(-std::abs(w) / sp.stribeck_speed_rad_s);
  return (drive - coulomb * sgn - sp.viscous_friction_n_m_s_rad * w) / sp.inertia_kg_m2;
}

void DevastatorTwin::Substep(double h) {
  const TwinParams& p = params_;
  const double r = p.geometry.wheel_radius_m;
  const double half_b = p.geometry.track_width_m / 2.0;

  // H-bridge and supply (sag from the previous substep's currents).
  supply_v_ = p.supply_voltage_v - p.bridge_drop_v -
              p.battery_resistance_ohm * (std::abs(left_.current_a) + std::abs(right_.current_a));
  supply_v_ = std::max(0.0, supply_v_);

  auto advance_current = [&](const TwinSideParams& sp, SideState& s, double duty) {
    const double v = duty * supply_v_;
    const double i_ss = (v - sp.back_emf_v_s_rad * s.omega_rad_s) / sp.resistance_ohm;
    s.current_a = i_ss + (s.current_a - i_ss) * std::exp(-sp.resistance_ohm * h / sp.inductance_h);
  };
  advance_current(p.left, left_, duty_left_);
  advance_current(p.right, right_, duty_right_);

  // Track traction from slip against the ground.
  double f_left = 0.0, f_right = 0.0;
  if (!p.wheels_lifted) {
    const double f_max = p.traction_coefficient * p.mass_kg * kGravity_m_s2 / 2.0;
    const double slip_l = r * left_.omega_rad_s - (v_m_s_ - omega_z_rad_s_ * half_b);
    const double slip_r = r * right_.omega_rad_s - (v_m_s_ + omega_z_rad_s_ * half_b);
    f_left = f_max * std::tanh(slip_l / p.slip_velocity_m_s);
    f_right = f_max * std::tanh(slip_r / p.slip_velocity_m_s);
  }

  // Sprockets: semi-implicit Euler; friction may stop a sprocket but never reverse it.
  auto advance_side = [&](const TwinSideParams& sp, SideState& s, double traction) {
    const double w0 = s.omega_rad_s;
    double w1 = w0 + h * SideDerivative(sp, s, traction);
    if (w0 != 0.0 && w0 * w1 < 0.0) w1 = 0.0;
    if (std::abs(w1) < 1e-6) w1 = 0.0;
    s.omega_rad_s = w1;
    s.angle_rad += 0.5 * (w0 + w1) * h;
  };
  advance_side(p.left, left_, f_left);
  advance_side(p.right, right_, f_right);

  if (p.wheels_lifted) return;

  // Body.
  const double g = kGravity_m_s2;
  const double roll =
      p.rolling_resistance * p.mass_kg * g * std::tanh(v_m_s_ / p.slip_velocity_m_s);
  const double m_turn = p.turning_resistance * p.mass_kg * g * p.track_contact_length_m / 4.0;
  const double turn = m_turn * std::tanh(omega_z_rad_s_ / p.turning_smoothing_rad_s);
  const double v0 = v_m_s_, w0 = omega_z_rad_s_;
  v_m_s_ += h * (f_left + f_right - roll) / p.mass_kg;
  omega_z_rad_s_ += h * ((f_right - f_left) * half_b - turn) / p.yaw_inertia_kg_m2;
  pose_ = IntegrateUnicycle(pose_, {0.5 * (v0 + v_m_s_), 0.5 * (w0 + omega_z_rad_s_)}, h);
}

void DevastatorTwin::SampleSensors(double dt_s) {
  const TwinParams& p = params_;
  const double cpr = p.encoder_counts_per_rev;
  const auto counts = [cpr](double angle) {
    return static_cast<std::int64_t>(std::floor(angle * cpr / kTwoPi));
  };
  const std::int64_t cl = counts(left_.angle_rad), cr = counts(right_.angle_rad);
  if (dt_s > 0.0) {
    sensors_.encoder_speed.left_rad_s =
        static_cast<double>(cl - sensors_.encoder_left_counts) * kTwoPi / cpr / dt_s;
    sensors_.encoder_speed.right_rad_s =
        static_cast<double>(cr - sensors_.encoder_right_counts) * kTwoPi / cpr / dt_s;
  } else {
    sensors_.encoder_speed = {};
  }
  sensors_.encoder_left_counts = cl;
  sensors_.encoder_right_counts = cr;
  sensors_.time_s = static_cast<double>(time_ns_) * 1e-9;

  sensors_.gyro_rad_s = {p.gyro_noise_rad_s * rng_.Normal(), p.gyro_noise_rad_s * rng_.Normal(),
                         omega_z_rad_s_ + gyro_bias_rad_s_ + p.gyro_noise_rad_s * rng_.Normal()};
  sensors_.accel_m_s2 = {accel_m_s2_ + p.accel_noise_m_s2 * rng_.Normal(),
                         v_m_s_ * omega_z_rad_s_ + p.accel_noise_m_s2 * rng_.Normal(),
                         kGravity_m_s2 + p.accel_noise_m_s2 * rng_.Normal()};
  // Earth field in the body frame, then soft iron (horizontal 2x2) and hard iron.
  const double rel = p.mag_north_rad - pose_.psi_rad;
  const double bx = p.mag_horizontal_ut * std::cos(rel), by = p.mag_horizontal_ut * std::sin(rel);
  const auto& s = p.mag_soft_iron;
  sensors_.mag_ut = {s[0] * bx + s[1] * by + p.mag_hard_iron_ut[0] + p.mag_noise_ut * rng_.Normal(),
                     s[2] * bx + s[3] * by + p.mag_hard_iron_ut[1] + p.mag_noise_ut * rng_.Normal(),
                     p.mag_vertical_ut + p.mag_hard_iron_ut[2] + p.mag_noise_ut * rng_.Normal()};

  truth_.time_s = static_cast<double>(time_ns_) * 1e-9;
  truth_.pose = pose_;
  truth_.twist = {v_m_s_, omega_z_rad_s_};
  truth_.wheels = {left_.omega_rad_s, right_.omega_rad_s};
  truth_.current_left_a = left_.current_a;
  truth_.current_right_a = right_.current_a;
  truth_.supply_v = supply_v_;
  truth_.gyro_bias_rad_s = gyro_bias_rad_s_;
  truth_.accel_forward_m_s2 = accel_m_s2_;
}

double DevastatorTwin::UncalibratedMagHeading() const {
  return WrapAngle(params_.mag_north_rad - std::atan2(sensors_.mag_ut.y(), sensors_.mag_ut.x()));
}

}  // namespace ugv
