#include "ugv/control/controller.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/control/pid.h"
#include "ugv/control/smc.h"
#include "ugv/control/smc_robust.h"
#include "ugv/core/error.h"

namespace ugv {

void ControllerTraits::Check(const Entry& e) {
  if (!e.make) throw InputError(fmt::format("controller '{}': no way to make it", e.name));
  if (e.parameters == nullptr)
    throw InputError(fmt::format("controller '{}': no parameter table", e.name));
  if (e.parameters->owner() != e.name)
    throw InputError(fmt::format("controller '{}': its parameter table is named '{}'", e.name,
                                 e.parameters->owner()));
}

std::vector<ControllerEntry> ControllerTraits::BuiltIn() {
  // The built-in controllers, in the order help texts list them: one line each
  // (every entry is defined in its controller's own files).
  return {SmcControllerEntry(), SmcListingControllerEntry(), PidControllerEntry(),
          SmcRobustControllerEntry()};
}

ControllerEntry FindController(const std::string& name, const std::string& where) {
  if (auto e = ControllerRegistry::Get().Find(name)) return *std::move(e);
  throw InputError(fmt::format("{}unknown controller '{}' (known: {})",
                               where.empty() ? "" : where + ": ", name,
                               ControllerRegistry::Get().NameList()));
}

ControllerConfig ResolveController(const std::string& name, const ControllerSettings& settings,
                                   double sample_time_s, const std::string& where) {
  const ControllerEntry e = FindController(name, where);
  std::vector<double> values = e.parameters->Defaults(sample_time_s);
  const std::string who = e.parameters->Who(where);
  e.parameters->Apply(values, settings, who);
  // The loop runs at the mission's sample time: a setting that says otherwise
  // would make the controller integrate and differentiate with the wrong step.
  for (std::size_t i = 0; i < e.parameters->size(); ++i) {
    const ParameterSpec& row = (*e.parameters)[i];
    if (row.loop_sample_time && values[i] != sample_time_s)
      throw InputError(fmt::format(
          "{}: {} = {:g} s differs from the control loop's sample time {:g} s (the mission's "
          "sample_time_s); set the sample time in the mission, not in the controller settings",
          who, row.name, values[i], sample_time_s));
  }
  return {name, ParameterValues(e.parameters, std::move(values))};
}

std::unique_ptr<Controller> MakeController(const ControllerConfig& config) {
  const ControllerEntry e = FindController(config.controller);
  UGV_DEMAND(config.parameters.table_ptr() == e.parameters);
  std::unique_ptr<Controller> c = e.make(config.parameters);
  UGV_DEMAND(c != nullptr && c->Name() == config.controller);
  return c;
}

std::unique_ptr<Controller> MakeController(const std::string& name,
                                           const ControllerSettings& settings,
                                           double sample_time_s) {
  return MakeController(ResolveController(name, settings, sample_time_s));
}

std::vector<std::string> ControllerNames() { return ControllerRegistry::Get().Names(); }

std::vector<ControllerEntry> RegisteredControllers() { return ControllerRegistry::Get().All(); }

std::optional<std::string> ImplausibleControllerInput(const ControllerInput& in) {
  struct Field {
    const char* name;
    double value;
    double max_abs;
    const char* unit;
  };
  const Field fields[] = {{"x_m", in.pose.x_m, 1e6, "m"},
                          {"y_m", in.pose.y_m, 1e6, "m"},
                          {"psi_rad", in.pose.psi_rad, 1e6, "rad"},
                          {"v_m_s", in.v_m_s, 100.0, "m/s"},
                          {"omega_rad_s", in.omega_rad_s, 100.0, "rad/s"},
                          {"vx_world_m_s", in.velocity_world_m_s.x, 100.0, "m/s"},
                          {"vy_world_m_s", in.velocity_world_m_s.y, 100.0, "m/s"},
                          {"v_ref_m_s", in.v_ref_m_s, 100.0, "m/s"},
                          {"psi_ref_rad", in.psi_ref_rad, 1e6, "rad"}};
  for (const Field& f : fields)
    if (!(std::abs(f.value) <= f.max_abs))
      return fmt::format("{} = {:g} is out of range (|{}| <= {:g} {})", f.name, f.value, f.name,
                         f.max_abs, f.unit);
  return std::nullopt;
}

void RegisterController(ControllerEntry entry) { ControllerRegistry::Get().Add(std::move(entry)); }

ParameterRelation ActuationRelation() {
  return {"v_max", "> v_min", [](const ParameterLookup& v) { return v("v_max") > v("v_min"); }};
}

}  // namespace ugv
