#pragma once
// What simulate() and montecarlo() share: the mission with its settings and the
// plant, resolved as `ugv simulate` resolves --mission, --settings and --plant.

#include <optional>
#include <string>

#include "common.h"
#include "ugv/sim/simulator.h"

namespace ugv::python {

struct SimSetupPy {
  Mission mission;
  std::string controller;
  PlantSpec plant;
};

/// `controller`: a name, None: the settings file's, else "smc". `mission`: a built-in name or a
/// mission YAML; `settings`: None, a settings YAML path (as --settings) or a dict of the
/// controller's settings; `apf`: None or a dict of APF gains; `plant`: None (the default plant),
/// "twin", a model file path or a ugv.Model. Mission warnings become Python warnings.
SimSetupPy ResolveSim(const std::string& mission, const std::optional<std::string>& controller,
                      const py::object& settings, const py::object& apf, const py::object& plant);

}  // namespace ugv::python
