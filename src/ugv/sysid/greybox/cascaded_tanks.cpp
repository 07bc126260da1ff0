#include "ugv/sysid/greybox/cascaded_tanks.h"

#include <algorithm>
#include <cmath>

namespace ugv {
namespace {

// clang-format off
enum : int {
  kK1, kK2, kK3, kK4, kK5, kH1, kH2, kOffset, kSmoothing, kSensorQuadratic, kSensorCubic,
  kPumpThreshold, kExponentUpper, kExponentLower, kCount
};
// clang-format on

class CascadedTanks final : public GreyboxEquations<CascadedTanks> {
 public:
  std::string name() const override { return "cascaded-tanks"; }
  std::string summary() const override {
    return "Cascaded Tanks benchmark: Torricelli outflow of two tanks, overflow of both, an "
           "uncalibrated (cubic) level sensor; pump voltage [V] -> lower tank level [V]";
  }
  std::vector<Channel> inputs() const override { return {{"u", "V"}}; }
  std::vector<Channel> outputs() const override { return {{"y", "V"}}; }
  std::vector<GreyboxState> states() const override {
    return {{"upper_level", "V", 5.0}, {"lower_level", "V", 5.0}};
  }
  int DefaultSubsteps(double ts_s) const override {
    return std::max(1, static_cast<int>(std::ceil(ts_s / 1.0 - 1e-9)));
  }
  std::vector<GreyboxParameter> parameters() const override {
    std::vector<GreyboxParameter> p(kCount);
    p[kK1] = {"k1", "V^0.5/s", 0.1, 0.0, 10.0, false, "upper tank outflow coefficient"};
    p[kK2] = {"k2", "V^0.5/s", 0.1, 0.0, 10.0, false, "inflow of the lower tank from the upper"};
    p[kK3] = {"k3", "V^0.5/s", 0.1, 0.0, 10.0, false, "lower tank outflow coefficient"};
    p[kK4] = {"k4", "1/s", 0.05, 0.0, 10.0, false, "pump gain (level per second per volt)"};
    p[kK5] = {"k5",
              "-",
              0.5,
              0.0,
              10.0,
              false,
              "overflow of the upper tank into the lower: the fraction that reaches it times the "
              "ratio of the tank sections (level rate of the lower per level rate of the upper)"};
    p[kH1] = {"h1",
              "V",
              10.0,
              0.1,
              100.0,
              true,
              "upper tank overflow level: fixes the scale of the upper level, which the lower "
              "tank's sensor cannot observe"};
    p[kH2] = {"h2", "V", 10.0, 0.1, 100.0, false, "lower tank overflow level (sensor range)"};
    p[kOffset] = {"sensor_offset",
                  "V",
                  0.0,
                  -10.0,
                  10.0,
                  false,
                  "reading of the lower tank's sensor when the tank is empty"};
    p[kSmoothing] = {"overflow_smoothing",
                     "V",
                     0.05,
                     1e-4,
                     10.0,
                     true,
                     "e, width of the smoothed overflow switch (numerical)"};
    p[kSensorQuadratic] = {"sensor_quadratic",
                           "1/V",
                           0.0,
                           -1.0,
                           1.0,
                           false,
                           "b2 of the sensor's calibration y = offset + x2 + b2 x2^2 + b3 x2^3 "
                           "(the benchmark's sensors are not calibrated); 0: linear sensor"};
    p[kSensorCubic] = {
        "sensor_cubic", "1/V^2", 0.0, -1.0, 1.0, false, "b3 of the sensor's calibration (above)"};
    p[kPumpThreshold] = {"pump_threshold",
                         "V",
                         0.0,
                         0.0,
                         10.0,
                         true,
                         "u0: the pump delivers k4 max(u - u0, 0); "
                         "0: flow proportional to the voltage"};
    p[kExponentUpper] = {"outflow_exponent_upper",
                         "-",
                         0.5,
                         0.1,
                         2.0,
                         true,
                         "a1 of the upper tank's outflow k1 x1^a1 (Torricelli: 1/2)"};
    p[kExponentLower] = {"outflow_exponent_lower",
                         "-",
                         0.5,
                         0.1,
                         2.0,
                         true,
                         "a2 of the lower tank's outflow k3 x2^a2 (Torricelli: 1/2)"};
    return p;
  }
  void InitialState(const double* y0, const double* /*u0*/, const double* p,
                    double* x0) const override {
    x0[1] = LowerLevel(y0[0], p);
    // The lower tank at equilibrium: k2 x1^a1 = k3 x2^a2.
    const double ratio = p[kK2] > 0.0 ? p[kK3] / p[kK2] : 1.0;
    x0[0] = std::pow(ratio * std::pow(std::max(0.0, x0[1]), p[kExponentLower]),
                     1.0 / p[kExponentUpper]);
  }

  template <typename T>
  void f(const T* x, const double* u, const T* p, T* dx) const {
    using std::sqrt;
    using std::tanh;
    const T s1 = 0.5 * (1.0 + tanh((x[0] - p[kH1]) / p[kSmoothing]));
    const T s2 = 0.5 * (1.0 + tanh((x[1] - p[kH2]) / p[kSmoothing]));
    const T q1 = Outflow(SmoothPositive(x[0], 1e-3), p[kExponentUpper]);
    const T q2 = Outflow(SmoothPositive(x[1], 1e-3), p[kExponentLower]);
    // max(u - u0, 0): k4 u itself at u0 = 0 (for u >= 0), whether u0 is
    // free or not (a smoothed max would differ there, and the derivative
    // passes of a fit would then see different models).
    const T inflow = u[0] > p[kPumpThreshold] ? p[kK4] * (u[0] - p[kPumpThreshold]) : T(0.0);
    dx[0] = (1.0 - s1) * inflow - p[kK1] * q1;
    dx[1] = (1.0 - s2) * (p[kK2] * q1 + p[kK5] * s1 * inflow) - p[kK3] * q2;
  }

  template <typename T>
  void g(const T* x, const double* /*u*/, const T* p, T* y) const {
    y[0] = Sensor(x[1], p);
  }

 private:
  // h^a as sqrt(h) h^(a - 1/2): Torricelli's sqrt(h) to the last bit at
  // a = 1/2 (a fixed 1/2 skips the power: GreyboxConstant). An empty tank
  // (h = 0) has no outflow whatever the exponent.
  template <typename T>
  static T Outflow(const T& h, const T& a) {
    using std::exp;
    using std::log;
    using std::sqrt;
    const T root = sqrt(h);
    if ((a == 0.5 && GreyboxConstant(a)) || !(h > 1e-300)) return root;
    return root * exp((a - 0.5) * log(h));
  }
  template <typename T>
  static T Sensor(const T& x2, const T* p) {
    return p[kOffset] + x2 * (1.0 + x2 * (p[kSensorQuadratic] + x2 * p[kSensorCubic]));
  }
  // The level x2 the sensor reads as y: Newton on the calibration from the
  // linear guess (the cubic is monotonic over the levels of a fitted model;
  // where its slope vanishes the linear guess is kept).
  static double LowerLevel(double y, const double* p) {
    const double linear = y - p[kOffset];
    double x2 = linear;
    for (int i = 0; i < 50; ++i) {
      const double slope = 1.0 + x2 * (2.0 * p[kSensorQuadratic] + 3.0 * x2 * p[kSensorCubic]);
      if (!(slope > 1e-6)) return linear;
      const double step = (Sensor(x2, p) - y) / slope;
      x2 -= step;
      if (std::abs(step) < 1e-12 * (1.0 + std::abs(x2))) return x2;
    }
    return std::isfinite(x2) ? x2 : linear;
  }
};

}  // namespace

std::shared_ptr<const GreyboxStructure> CascadedTanksStructure() {
  static const auto s = std::make_shared<const CascadedTanks>();
  return s;
}

}  // namespace ugv
