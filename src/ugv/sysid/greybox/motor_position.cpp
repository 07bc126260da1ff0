#include "ugv/sysid/greybox/motor_position.h"

#include <algorithm>
#include <cmath>

namespace ugv {
namespace {

enum : int { kGain, kDamping, kCoulomb, kStiction, kStribeck, kSmoothing, kCount };

class MotorPosition final : public GreyboxEquations<MotorPosition> {
 public:
  std::string name() const override { return "motor-position"; }
  std::string summary() const override {
    return "DC motor + load with viscous, Coulomb and Stribeck friction, position sensor; "
           "voltage [V] -> position [rad], the speed a hidden state";
  }
  std::vector<Channel> inputs() const override { return {{"voltage_v", "V"}}; }
  std::vector<Channel> outputs() const override { return {{"position_rad", "rad"}}; }
  std::vector<GreyboxState> states() const override {
    return {{"position", "rad", 10.0}, {"speed", "rad/s", 10.0}};
  }
  // RK4 is stable for h |lambda| < 2.78; the friction's slope at rest, s / w_e,
  // is the fastest (a few thousand 1/s): 0.25 ms steps.
  int DefaultSubsteps(double ts_s) const override {
    return std::max(1, static_cast<int>(std::ceil(ts_s / 2.5e-4 - 1e-9)));
  }
  std::vector<GreyboxParameter> parameters() const override {
    std::vector<GreyboxParameter> p(kCount);
    p[kGain] = {
        "gain_per_inertia", "rad/s^2/V", 100.0, 0.0, 1e6, false, "a = K/J, acceleration per volt"};
    p[kDamping] = {"viscous_per_inertia",
                   "1/s",
                   5.0,
                   0.0,
                   1e4,
                   false,
                   "d = b/J, viscous friction (1/d: the mechanical time constant)"};
    p[kCoulomb] = {"coulomb_per_inertia",        "rad/s^2", 50.0, 0.0, 1e6, false,
                   "c = F_c/J, Coulomb friction"};
    p[kStiction] = {"stiction_per_inertia",          "rad/s^2", 50.0, 0.0, 1e6, false,
                    "s = F_s/J, break-away friction"};
    p[kStribeck] = {"stribeck_speed_rad_s",
                    "rad/s",
                    0.5,
                    1e-3,
                    100.0,
                    true,
                    "w_s, decay of stiction into Coulomb friction"};
    p[kSmoothing] = {"friction_smoothing_rad_s",
                     "rad/s",
                     0.05,
                     1e-4,
                     10.0,
                     true,
                     "w_e, smoothing of sgn(w) (numerical)"};
    return p;
  }
  void InitialState(const double* y0, const double*, const double*, double* x0) const override {
    x0[0] = y0[0];  // the position is measured
    x0[1] = 0.0;    // the speed is not: at rest
  }
  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::exp;
    using std::tanh;
    const T r = x[1] / p[kStribeck];
    const T friction =
        (p[kCoulomb] + (p[kStiction] - p[kCoulomb]) * exp(-r * r)) * tanh(x[1] / p[kSmoothing]);
    dx[0] = x[1];
    dx[1] = p[kGain] * u[0] - p[kDamping] * x[1] - friction;
  }
  template <typename T>
  void g(const T* x, const double*, const T*, T* y) const {
    y[0] = x[0];
  }
};

}  // namespace

std::shared_ptr<const GreyboxStructure> MotorPositionStructure() {
  static const auto s = std::make_shared<const MotorPosition>();
  return s;
}

}  // namespace ugv
