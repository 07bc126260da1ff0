// Controllers by name (the registry of `--controller`): one step at a time on
// the input a navigation estimate and the APF give, as `ugv replay-controller`.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "common.h"
#include "ugv/control/controller.h"
#include "ugv/core/error.h"

namespace ugv::python {
namespace {

py::dict OutputDict(const ControllerOutput& o) {
  py::dict d;
  d["v_cmd"] = o.v_cmd;
  d["omega_cmd"] = o.omega_cmd;
  d["pwm_left_us"] = o.pwm.left_us;
  d["pwm_right_us"] = o.pwm.right_us;
  d["x_e_m"] = o.diag.x_e_m;
  d["y_e_m"] = o.diag.y_e_m;
  d["psi_e_rad"] = o.diag.psi_e_rad;
  d["s1"] = o.diag.s1;
  d["s2"] = o.diag.s2;
  d["saturated"] = o.diag.Saturated();
  d["mode"] = o.diag.mode == ControlMode::kTrack ? "track" : "turn-in-place";
  return d;
}

ControllerOutput Step(Controller& c, double x_m, double y_m, double psi_rad, double v_m_s,
                      double omega_rad_s, double v_ref_m_s, double psi_ref_rad, double vx_world_m_s,
                      double vy_world_m_s) {
  ControllerInput in;
  in.pose = {x_m, y_m, psi_rad};
  in.v_m_s = v_m_s;
  in.omega_rad_s = omega_rad_s;
  in.velocity_world_m_s = {vx_world_m_s, vy_world_m_s};
  in.v_ref_m_s = v_ref_m_s;
  in.psi_ref_rad = psi_ref_rad;
  if (const auto bad = ImplausibleControllerInput(in)) throw InputError(*bad);
  return c.Compute(in);
}

}  // namespace

void BindControl(py::module_& m) {
  py::class_<Controller>(m, "Controller",
                         "A controller of the registry (smc, smc-listing, pid, smc-robust, ...).")
      .def(py::init([](const std::string& name, const NamedValues& settings, double ts) {
             return MakeController(name, settings, ts);
           }),
           py::arg("name"), py::arg("settings") = NamedValues{}, py::arg("sample_time_s") = 0.1,
           "The controller `name` with its settings (a dict over its parameter table's "
           "defaults) at sample time sample_time_s.")
      .def_property_readonly("name", &Controller::Name)
      .def_property_readonly("settings", &Controller::Settings, "Every parameter by name.")
      .def("configure", &Controller::Configure, py::arg("settings"),
           "Overrides parameters by name and resets the state.")
      .def("reset", &Controller::Reset, "Back to the initial state.")
      .def(
          "step",
          [](Controller& c, double x_m, double y_m, double psi_rad, double v_m_s,
             double omega_rad_s, double v_ref_m_s, double psi_ref_rad, double vx_world_m_s,
             double vy_world_m_s) {
            return OutputDict(Step(c, x_m, y_m, psi_rad, v_m_s, omega_rad_s, v_ref_m_s, psi_ref_rad,
                                   vx_world_m_s, vy_world_m_s));
          },
          py::arg("x_m"), py::arg("y_m"), py::arg("psi_rad"), py::arg("v_m_s"),
          py::arg("omega_rad_s"), py::arg("v_ref_m_s"), py::arg("psi_ref_rad"),
          py::arg("vx_world_m_s") = 0.0, py::arg("vy_world_m_s") = 0.0,
          "One sample: the estimated pose and speeds and the APF references -> commands and "
          "PWM (a dict), as the simulator and the companion compute them.");
  m.def("controller_names", &ControllerNames, "The registered controllers.");
}

}  // namespace ugv::python
