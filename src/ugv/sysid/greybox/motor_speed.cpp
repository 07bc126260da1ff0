#include "ugv/sysid/greybox/motor_speed.h"

#include <algorithm>
#include <cmath>

namespace ugv {
namespace {

enum : int { kGain, kDamping, kCoulomb, kSmoothing, kOffset, kCount };

class MotorSpeed final : public GreyboxEquations<MotorSpeed> {
 public:
  std::string name() const override { return "motor-speed"; }
  std::string summary() const override {
    return "DC motor + load with viscous and Coulomb friction, speed sensor with an offset; "
           "voltage [V] -> speed [rad/s]";
  }
  std::vector<Channel> inputs() const override { return {{"voltage_v", "V"}}; }
  std::vector<Channel> outputs() const override { return {{"speed_rad_s", "rad/s"}}; }
  std::vector<GreyboxState> states() const override { return {{"speed", "rad/s", 10.0}}; }
  // RK4 is stable for h |lambda| < 2.78; the friction's slope at rest, c / w_e,
  // is the fastest: 0.1 ms steps up to c / w_e = 2.78e4 1/s.
  int DefaultSubsteps(double ts_s) const override {
    return std::max(1, static_cast<int>(std::ceil(ts_s / 1e-4 - 1e-9)));
  }
  std::vector<GreyboxParameter> parameters() const override {
    std::vector<GreyboxParameter> p(kCount);
    p[kGain] = {
        "gain_per_inertia", "rad/s^2/V", 100.0, 0.0, 1e9, false, "a = K/J, acceleration per volt"};
    p[kDamping] = {"viscous_per_inertia",
                   "1/s",
                   5.0,
                   0.0,
                   1e6,
                   false,
                   "d = b/J, viscous friction (1/d: the mechanical time constant)"};
    p[kCoulomb] = {"coulomb_per_inertia",        "rad/s^2", 10.0, 0.0, 1e9, false,
                   "c = F_c/J, Coulomb friction"};
    p[kSmoothing] = {"friction_smoothing_rad_s",
                     "rad/s",
                     0.05,
                     1e-6,
                     1e6,
                     true,
                     "w_e, smoothing of sgn(w) (numerical)"};
    p[kOffset] = {"sensor_offset", "rad/s", 0.0, -1e9, 1e9, false, "the sensor's reading at rest"};
    return p;
  }
  void InitialState(const double* y0, const double*, const double* p, double* x0) const override {
    x0[0] = y0[0] - p[kOffset];
  }
  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::tanh;
    dx[0] = p[kGain] * u[0] - p[kDamping] * x[0] - p[kCoulomb] * tanh(x[0] / p[kSmoothing]);
  }
  template <typename T>
  void g(const T* x, const double*, const T* p, T* y) const {
    y[0] = p[kOffset] + x[0];
  }
};

}  // namespace

std::shared_ptr<const GreyboxStructure> MotorSpeedStructure() {
  static const auto s = std::make_shared<const MotorSpeed>();
  return s;
}

}  // namespace ugv
