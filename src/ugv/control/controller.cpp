#include "ugv/control/controller.h"

#include <fmt/format.h>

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
  e.parameters->Apply(values, settings, e.parameters->Who(where));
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

void RegisterController(ControllerEntry entry) { ControllerRegistry::Get().Add(std::move(entry)); }

ParameterRelation ActuationRelation() {
  return {"v_max", "> v_min", [](const ParameterLookup& v) { return v("v_max") > v("v_min"); }};
}

}  // namespace ugv
