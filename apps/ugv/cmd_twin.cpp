// ugv twin: drive the digital twin with a constant PWM and report what it does.

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/model/twin.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string twin;
  std::string pwm = "9000,9000";
  double duration_s = 10.0;
  std::uint64_t seed = 1;
  bool lifted = false;
  bool json = false;
};

const bool kRegistered = RegisterCommand({
    "twin",
    "Drive the digital twin at a constant PWM and print speeds, pose and currents",
    15,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--twin", o->twin,
                     "Twin parameter file (default: config/devastator_twin.yaml)");
      app.add_option("--pwm", o->pwm, "Left,right PWM in us (-20000..20000)")
          ->capture_default_str();
      app.add_option("--duration", o->duration_s, "Seconds to drive")
          ->capture_default_str()
          ->check(CLI::Range(0.1, 3600.0));
      app.add_option("--seed", o->seed, "Noise seed")->capture_default_str();
      app.add_flag("--lifted", o->lifted, "No ground contact (bench test of the drive alone)");
      app.add_flag("--json", o->json, "Print one JSON object");
      return [o]() {
        TwinParams p = LoadTwinParams(o->twin.empty() ? DefaultTwinParamsPath() : o->twin);
        p.wheels_lifted = p.wheels_lifted || o->lifted;
        const std::vector<double> pwm = ParseDoubleList(o->pwm, "--pwm");
        if (pwm.size() != 2) throw InputError("--pwm: expected two values LEFT,RIGHT");
        for (const double v : pwm)
          if (!(std::abs(v) <= p.pwm_period_us))
            throw InputError(fmt::format("--pwm: {} us is outside -{} .. {} us (the PWM period)", v,
                                         p.pwm_period_us, p.pwm_period_us));
        DevastatorTwin twin(p, o->seed);
        const int steps = static_cast<int>(o->duration_s / 0.1 + 0.5);
        for (int k = 0; k < steps; ++k) twin.Step(pwm[0], pwm[1], 0.1);
        const TwinTruth& t = twin.truth();
        const TwinSensors& s = twin.sensors();
        if (o->json) {
          nlohmann::json j = {{"time_s", t.time_s},
                              {"omega_left_rad_s", t.wheels.left_rad_s},
                              {"omega_right_rad_s", t.wheels.right_rad_s},
                              {"encoder_left_rad_s", s.encoder_speed.left_rad_s},
                              {"encoder_right_rad_s", s.encoder_speed.right_rad_s},
                              {"v_m_s", t.twist.v_m_s},
                              {"omega_rad_s", t.twist.omega_rad_s},
                              {"x_m", t.pose.x_m},
                              {"y_m", t.pose.y_m},
                              {"psi_rad", t.pose.psi_rad},
                              {"current_left_a", t.current_left_a},
                              {"current_right_a", t.current_right_a}};
          fmt::print("{}\n", j.dump());
          return 0;
        }
        fmt::print("after {:.1f} s at PWM ({}, {}) us{}:\n", t.time_s, pwm[0], pwm[1],
                   p.wheels_lifted ? ", lifted" : "");
        fmt::print("  wheel speeds   L {:7.3f}  R {:7.3f} rad/s (encoders {:.3f}, {:.3f})\n",
                   t.wheels.left_rad_s, t.wheels.right_rad_s, s.encoder_speed.left_rad_s,
                   s.encoder_speed.right_rad_s);
        fmt::print("  body           v {:.3f} m/s  omega {:.3f} rad/s\n", t.twist.v_m_s,
                   t.twist.omega_rad_s);
        fmt::print("  pose           x {:.3f} m  y {:.3f} m  psi {:.3f} rad\n", t.pose.x_m,
                   t.pose.y_m, t.pose.psi_rad);
        fmt::print("  currents       L {:.3f}  R {:.3f} A\n", t.current_left_a, t.current_right_a);
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
