#include "ugv/control/controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/control/pid.h"
#include "ugv/control/smc.h"
#include "ugv/core/error.h"

namespace ugv {

PwmCommand MapToPwm(const ActuationParams& a, double v_cmd, double omega_cmd,
                    ControllerDiagnostics* diag) {
  const double left = a.pwm_scale_us * (v_cmd - omega_cmd);
  const double right = a.pwm_scale_us * (v_cmd + omega_cmd);
  PwmCommand pwm{std::clamp(left, -a.pwm_limit_us, a.pwm_limit_us),
                 std::clamp(right, -a.pwm_limit_us, a.pwm_limit_us)};
  if (diag != nullptr) diag->pwm_clipped = pwm.left_us != left || pwm.right_us != right;
  return pwm;
}

std::unique_ptr<Controller> MakeController(const std::string& name,
                                           const ControllerSettings& settings,
                                           double sample_time_s) {
  std::unique_ptr<Controller> c;
  if (name == "smc") {
    c = std::make_unique<SmcController>(SmcEquationPreset(sample_time_s));
  } else if (name == "smc-listing") {
    c = std::make_unique<SmcController>(SmcListingPreset(sample_time_s));
  } else if (name == "pid") {
    PidParams p;
    p.sample_time_s = sample_time_s;
    c = std::make_unique<PidController>(p);
  } else {
    std::string known;
    for (const auto& n : ControllerNames()) known += (known.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("unknown controller '{}' (known: {})", name, known));
  }
  if (!settings.empty()) c->Configure(settings);
  return c;
}

std::vector<std::string> ControllerNames() { return {"smc", "smc-listing", "pid"}; }

namespace detail {

void ApplySettings(const ControllerSettings& settings, const SettingField* fields,
                   std::size_t count, const std::string& who) {
  for (const auto& [key, value] : settings) {
    const std::string& name = key;  // clang 14 cannot capture a structured binding
    const SettingField* f =
        std::find_if(fields, fields + count, [&](const SettingField& x) { return name == x.name; });
    if (f == fields + count) {
      std::string known;
      for (std::size_t i = 0; i < count; ++i)
        known += (i ? ", " : "") + std::string(fields[i].name);
      throw InputError(fmt::format("{}: unknown setting '{}' (known: {})", who, key, known));
    }
    if (!std::isfinite(value))
      throw InputError(fmt::format("{}: setting '{}' must be finite", who, key));
    *f->value = value;
  }
}

ControllerSettings ReadSettings(const SettingField* fields, std::size_t count) {
  ControllerSettings out;
  for (std::size_t i = 0; i < count; ++i) out[fields[i].name] = *fields[i].value;
  return out;
}

}  // namespace detail
}  // namespace ugv
