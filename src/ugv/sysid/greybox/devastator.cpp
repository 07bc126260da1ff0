#include "ugv/sysid/greybox/devastator.h"

#include <algorithm>
#include <cmath>
#include <memory>

namespace ugv {
namespace {

constexpr double kGravity_m_s2 = 9.80665;

// Parameter indices: per side (offset 0 left, kSide right), then shared.
enum Side : int {
  kEta,
  kInertia,
  kCoulomb,
  kStiction,
  kViscous,
  kStribeck,
  kResistance,
  kBackEmf,
  kSide
};
enum Shared : int {
  kSupply = 2 * kSide,
  kBridge,
  kPwmPeriod,
  kRadius,
  kTrackWidth,
  kMass,
  kYawInertia,
  kContactLength,
  kTraction,
  kSlipVelocity,
  kRolling,
  kTurning,
  kTurningSmoothing,
  kFrictionSmoothing,
  kCount
};

class DevastatorTracks final : public GreyboxEquations<DevastatorTracks> {
 public:
  std::string name() const override { return "devastator-tracks"; }
  std::string summary() const override {
    return "Devastator: 2 DC motors + gearboxes + friction with smooth stiction + tracks and "
           "body; PWM [us] -> wheel speeds [rad/s], left/right parameters separate";
  }
  std::vector<Channel> inputs() const override {
    return {{"pwm_left_us", "us"}, {"pwm_right_us", "us"}};
  }
  std::vector<Channel> outputs() const override {
    return {{"omega_left_rad_s", "rad/s"}, {"omega_right_rad_s", "rad/s"}};
  }
  std::vector<GreyboxState> states() const override {
    return {{"omega_left", "rad/s", 10.0},
            {"omega_right", "rad/s", 10.0},
            {"v", "m/s", 0.25},
            {"omega_z", "rad/s", 1.5}};
  }
  bool output_averaged() const override { return true; }
  int DefaultSubsteps(double ts_s) const override {
    return std::max(1, static_cast<int>(std::ceil(ts_s / 0.004 - 1e-9)));
  }

  // The parameters of one side (s = 0: left, 1: right), at s * kSide + k.
  static void SideParameters(int s, std::vector<GreyboxParameter>& p) {
    const std::string side = s == 0 ? "_left" : "_right";
    const std::string which = s == 0 ? "left" : "right";
    auto at = [&](int k) -> GreyboxParameter& {
      return p[static_cast<std::size_t>(s * kSide + k)];
    };
    at(kEta) = {"gear_efficiency" + side,
                "-",
                0.5,
                0.05,
                1.0,
                false,
                "eta, gearbox efficiency, " + which + " (start: a typical spur gearbox)"};
    at(kInertia) = {"inertia_kg_m2" + side,
                    "kg*m^2",
                    0.002,
                    5e-4,
                    0.05,
                    false,
                    "J, rotor + gearbox + sprocket + track at the sprocket, " + which};
    at(kCoulomb) = {"coulomb_friction_n_m" + side,
                    "N*m",
                    0.05,
                    0.0,
                    1.0,
                    false,
                    "tau_c, Coulomb friction at the sprocket, " + which};
    at(kStiction) = {"stiction_n_m" + side,
                     "N*m",
                     0.1,
                     0.0,
                     1.0,
                     false,
                     "tau_s, break-away torque (the PWM dead zone), " + which};
    at(kViscous) = {"viscous_friction_n_m_s_rad" + side, "N*m*s/rad", 0.001, 0.0, 0.1, false,
                    "b, viscous friction, " + which};
    at(kStribeck) = {"stribeck_speed_rad_s" + side,
                     "rad/s",
                     0.5,
                     0.01,
                     10.0,
                     true,
                     "w_s, decay of stiction into Coulomb friction, " + which};
    at(kResistance) = {"resistance_ohm" + side,
                       "ohm",
                       2.61,
                       0.1,
                       100.0,
                       true,
                       "R, armature resistance: 6 V / 2.3 A stall (motor data), " + which};
    at(kBackEmf) = {"back_emf_v_s_rad" + side,
                    "V*s/rad",
                    0.4064,
                    0.01,
                    10.0,
                    true,
                    "K_e at the sprocket: (6 V - 0.13 A R) / 13.93 rad/s (motor data), " + which};
  }

  std::vector<GreyboxParameter> parameters() const override {
    std::vector<GreyboxParameter> p(kCount);
    for (int s = 0; s < 2; ++s) SideParameters(s, p);
    p[kSupply] = {"supply_voltage_v", "V", 10.8, 0.0, 100.0, true, "V_supply, battery (3S Li-ion)"};
    p[kBridge] = {"bridge_drop_v", "V", 0.2, 0.0, 10.0, true, "V_bridge, H-bridge drop"};
    p[kPwmPeriod] = {"pwm_period_us", "us", 20000.0, 1.0, 1e6, true, "T_pwm, full-duty pulse"};
    p[kRadius] = {"wheel_radius_m", "m", 0.025, 1e-3, 1.0, true, "r, sprocket pitch radius"};
    p[kTrackWidth] = {"track_width_m", "m", 0.18, 1e-2, 10.0, true, "B, track separation"};
    p[kMass] = {"mass_kg", "kg", 1.6, 1e-2, 1e3, true, "m, robot mass"};
    p[kYawInertia] = {"yaw_inertia_kg_m2",
                      "kg*m^2",
                      0.0132,
                      1e-5,
                      1e3,
                      true,
                      "I_z, yaw inertia (box 0.225 x 0.22 m)"};
    p[kContactLength] = {"track_contact_length_m",       "m", 0.16, 1e-3, 10.0, true,
                         "l, track length on the ground"};
    p[kTraction] = {"traction_coefficient", "-", 0.6, 1e-3, 10.0, true, "mu, track traction"};
    p[kSlipVelocity] = {"slip_velocity_m_s",
                        "m/s",
                        0.05,
                        1e-3,
                        10.0,
                        true,
                        "v_0, slip at which traction saturates"};
    p[kRolling] = {"rolling_resistance", "-", 0.03, 0.0, 1.0, true, "c_rr, rolling resistance"};
    p[kTurning] = {"turning_resistance",
                   "-",
                   0.3,
                   0.0,
                   5.0,
                   false,
                   "mu_t, lateral track friction: skid-steer moment mu_t m g l / 4"};
    p[kTurningSmoothing] = {"turning_smoothing_rad_s",
                            "rad/s",
                            0.6,
                            1e-3,
                            100.0,
                            true,
                            "w_0, yaw rate at which the turning moment saturates"};
    p[kFrictionSmoothing] = {"friction_smoothing_rad_s",
                             "rad/s",
                             0.1,
                             1e-3,
                             10.0,
                             true,
                             "w_e, smoothing of sgn(w) in the friction (numerical)"};
    return p;
  }

  void InitialState(const double* y0, const double* /*u0*/, const double* p,
                    double* x0) const override {
    x0[0] = y0[0];
    x0[1] = y0[1];
    x0[2] = p[kRadius] * (y0[0] + y0[1]) / 2.0;
    x0[3] = p[kRadius] * (y0[1] - y0[0]) / p[kTrackWidth];
  }

  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::exp;
    using std::sqrt;
    using std::tanh;
    const T r = p[kRadius], half_b = p[kTrackWidth] / 2.0, m = p[kMass];
    const T vs = p[kSupply] - p[kBridge];
    const T f_max = p[kTraction] * m * (kGravity_m_s2 / 2.0);
    const T v0 = p[kSlipVelocity];
    const T we = p[kFrictionSmoothing];
    const T v = x[2], wz = x[3];
    const T slip[2] = {r * x[0] - (v - wz * half_b), r * x[1] - (v + wz * half_b)};
    T force[2];
    for (int s = 0; s < 2; ++s) {
      const T* q = p + s * kSide;
      const T w = x[s];
      T duty = u[s] / p[kPwmPeriod];
      if (duty > 1.0) duty = T(1.0);
      if (duty < -1.0) duty = T(-1.0);
      const T current = (duty * vs - q[kBackEmf] * w) / q[kResistance];
      force[s] = f_max * tanh(slip[s] / v0);
      const T speed = sqrt(w * w + we * we) - we;  // |w| smoothed
      const T friction =
          (q[kCoulomb] + (q[kStiction] - q[kCoulomb]) * exp(-speed / q[kStribeck])) * tanh(w / we) +
          q[kViscous] * w;
      dx[s] = (q[kEta] * q[kBackEmf] * current - force[s] * r - friction) / q[kInertia];
    }
    const T mg = m * kGravity_m_s2;
    dx[2] = (force[0] + force[1] - p[kRolling] * mg * tanh(v / v0)) / m;
    const T turn = p[kTurning] * mg * p[kContactLength] / 4.0;
    dx[3] =
        ((force[1] - force[0]) * half_b - turn * tanh(wz / p[kTurningSmoothing])) / p[kYawInertia];
  }

  template <typename T>
  void g(const T* x, const double* /*u*/, const T* /*p*/, T* y) const {
    y[0] = x[0];
    y[1] = x[1];
  }
};

}  // namespace

std::shared_ptr<const GreyboxStructure> DevastatorTracksStructure() {
  static const auto s = std::make_shared<const DevastatorTracks>();
  return s;
}

}  // namespace ugv
