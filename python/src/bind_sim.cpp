// Missions in closed loop (simulate, Monte-Carlo) as `ugv simulate` and
// `ugv montecarlo` run them, with the same JSON; the trace as numpy columns.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "common.h"
#include "models.h"
#include "sim_setup.h"
#include "ugv/core/error.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/sim_json.h"

namespace ugv::python {
namespace {

PlantSpec PlantFrom(const py::object& plant) {
  if (plant.is_none()) return DefaultPlantSpec();
  if (py::isinstance<PyModel>(plant)) {
    PlantSpec spec = ResolvePlantSpec("twin");  // the twin's geometry for odometry
    const std::shared_ptr<const IdentifiedModel> model = plant.cast<const PyModel&>().model;
    spec.source = "model " + model->Describe();
    spec.make_model = [model] { return model->MakePlant(); };
    return spec;
  }
  return ResolvePlantSpec(plant.cast<std::string>());
}

NamedValues ValuesFrom(const py::object& d) {
  return d.is_none() ? NamedValues{} : d.cast<NamedValues>();
}

struct PySimRun {
  SimResult result;
  std::string mission;
  std::uint64_t seed = 1;
};

// The `ugv simulate --json` object of one mission.
nlohmann::json RunJson(const PySimRun& r) {
  nlohmann::json j = MetricsJson(r.result.metrics);
  j["mission"] = r.mission;
  j["controller"] = r.result.controller;
  j["plant"] = r.result.plant_description;
  j["seed"] = r.seed;
  return j;
}

// The trace as one owned matrix whose columns the dict's arrays view (no copy per column).
py::dict TraceColumns(const std::vector<SimSample>& trace) {
  const std::vector<std::string> names = {"t_s",
                                          "x_m",
                                          "y_m",
                                          "psi_rad",
                                          "x_nav_m",
                                          "y_nav_m",
                                          "psi_nav_rad",
                                          "v_m_s",
                                          "omega_rad_s",
                                          "v_ref_m_s",
                                          "psi_ref_rad",
                                          "omega_left_rad_s",
                                          "omega_right_rad_s",
                                          "pwm_left_us",
                                          "pwm_right_us",
                                          "v_cmd",
                                          "omega_cmd",
                                          "cross_track_m",
                                          "clearance_m"};
  Eigen::MatrixXd m(static_cast<Eigen::Index>(trace.size()),
                    static_cast<Eigen::Index>(names.size()));
  for (std::size_t k = 0; k < trace.size(); ++k) {
    const SimSample& s = trace[k];
    m.row(static_cast<Eigen::Index>(k)) << s.t_s, s.truth.x_m, s.truth.y_m, s.truth.psi_rad,
        s.nav.x_m, s.nav.y_m, s.nav.psi_rad, s.v_m_s, s.omega_rad_s, s.v_ref_m_s, s.psi_ref_rad,
        s.wheels.left_rad_s, s.wheels.right_rad_s, s.control.pwm.left_us, s.control.pwm.right_us,
        s.control.v_cmd, s.control.omega_cmd, s.cross_track_m, s.clearance_m;
  }
  py::array all = ArrayOwning(std::move(m));
  py::dict d;
  py::object slice = py::module_::import("builtins").attr("slice");
  for (std::size_t i = 0; i < names.size(); ++i)
    d[py::str(names[i])] = all[py::make_tuple(slice(py::none()), py::int_(i))];
  return d;
}

py::dict StatDict(const Statistic& s, const char* tail = "p95") {
  py::dict d;
  d["mean"] = s.count > 0 ? py::object(py::float_(s.mean)) : py::object(py::none());
  d[tail] = s.count > 0 ? py::object(py::float_(s.p95)) : py::object(py::none());
  d["max"] = s.count > 0 ? py::object(py::float_(s.max)) : py::object(py::none());
  d["count"] = s.count;
  return d;
}

py::dict SummaryDict(const MonteCarloSummary& s) {
  py::dict d;
  d["runs"] = s.runs;
  d["requested_runs"] = s.requested_runs;
  d["partial"] = s.partial;
  d["successes"] = s.successes;
  d["success_rate"] = s.success_rate;
  d["terminations"] = py::dict(py::arg("goal") = s.goal, py::arg("collision") = s.collision,
                               py::arg("timeout") = s.timeout, py::arg("stuck") = s.stuck,
                               py::arg("plant_fault") = s.plant_fault);
  d["time_to_goal_s"] = StatDict(s.time_to_goal_s);
  d["max_abs_cross_track_m"] = StatDict(s.max_abs_cross_track_m);
  d["rms_cross_track_m"] = StatDict(s.rms_cross_track_m);
  d["final_distance_m"] = StatDict(s.final_distance_m);
  d["min_clearance_m"] = s.min_clearance_m.count > 0
                             ? py::object(StatDict(s.min_clearance_m, "p05"))
                             : py::object(py::none());
  d["command_total_variation"] = StatDict(s.command_total_variation);
  d["wall_time_s"] = s.wall_time_s;
  d["threads"] = s.threads;
  py::list runs;
  for (const SimMetrics& m : s.per_run) runs.append(ToPython(MetricsJson(m)));
  d["per_run"] = runs;
  return d;
}

void BindRun(py::module_& m) {
  py::class_<PySimRun>(m, "SimRun", "One closed-loop mission: metrics, trace, the CLI's JSON.")
      .def_property_readonly(
          "metrics", [](const PySimRun& r) { return ToPython(MetricsJson(r.result.metrics)); })
      .def_property_readonly("success", [](const PySimRun& r) { return r.result.metrics.success; })
      .def_property_readonly("termination",
                             [](const PySimRun& r) {
                               return std::string(TerminationName(r.result.metrics.termination));
                             })
      .def_property_readonly("controller", [](const PySimRun& r) { return r.result.controller; })
      .def_property_readonly("plant", [](const PySimRun& r) { return r.result.plant_description; })
      .def_property_readonly("mission", [](const PySimRun& r) { return r.mission; })
      .def_property_readonly(
          "trace", [](const PySimRun& r) { return TraceColumns(r.result.trace); },
          "The time series as a dict of float64 arrays (columns of one array).")
      .def(
          "json", [](const PySimRun& r) { return ToPython(RunJson(r)); },
          "The object `ugv simulate --json` prints for this mission.")
      .def(
          "json_text", [](const PySimRun& r) { return RunJson(r).dump(); },
          "The same as the command line's text (one line).")
      .def(
          "write_trace",
          [](const PySimRun& r, const std::string& path) { WriteTrace(path, r.result); },
          py::arg("path"), "Writes the trace CSV (the columns of `ugv simulate --out`).");
}

}  // namespace

SimSetupPy ResolveSim(const std::string& mission, const std::optional<std::string>& controller,
                      const py::object& settings, const py::object& apf, const py::object& plant) {
  SimSetupPy s;
  s.mission = ResolveMission(mission);
  s.controller = controller.value_or("smc");
  if (py::isinstance<py::str>(settings)) {
    const std::string path = settings.cast<std::string>();
    const GncSettings g = LoadGncSettings(path);
    s.controller =
        ChooseController(s.controller, controller.has_value(), g, "settings " + path, "controller");
    s.mission = ApplyGncSettings(std::move(s.mission), g, "settings " + path);
  } else if (!settings.is_none() || !apf.is_none()) {
    const GncSettings g{s.controller, ValuesFrom(settings), ValuesFrom(apf)};
    s.mission = ApplyGncSettings(std::move(s.mission), g, "settings");
  }
  FindController(s.controller, "controller");
  for (const std::string& w : MissionWarnings(s.mission))
    py::module_::import("warnings").attr("warn")(fmt::format("mission {}: {}", s.mission.name, w));
  s.plant = PlantFrom(plant);
  return s;
}

void BindSim(py::module_& m) {
  BindRun(m);
  m.def(
      "simulate",
      [](const std::string& mission, const std::optional<std::string>& controller,
         const py::object& plant, std::uint64_t seed, const py::object& settings,
         const py::object& apf, bool trace) {
        const SimSetupPy s = ResolveSim(mission, controller, settings, apf, plant);
        SimOptions o;
        o.controller = s.controller;
        o.plant = s.plant;
        o.seed = seed;
        o.record = trace;
        std::atomic<bool> stop{false};  // a mission has no stop hook: Ctrl-C waits for it
        PySimRun run{RunInterruptible([&] { return RunMission(s.mission, o); }, stop),
                     s.mission.name, seed};
        return run;
      },
      py::arg("mission") = "obstacle-free", py::arg("controller") = py::none(),
      py::arg("plant") = py::none(), py::arg("seed") = 1, py::arg("settings") = py::none(),
      py::arg("apf") = py::none(), py::arg("trace") = true,
      "One closed-loop mission as `ugv simulate`: a built-in mission or mission YAML, a "
      "controller by name with its settings (a dict, or a settings YAML as --settings), APF "
      "gains (dict), the plant (None: the default NARX, 'twin', a model file, a ugv.Model).");
  m.def(
      "montecarlo",
      [](const std::string& mission, const std::optional<std::string>& controller, int runs,
         std::uint64_t seed, const py::object& plant, const std::string& uncertainty, int threads,
         const py::object& settings, const py::object& apf) {
        const SimSetupPy s = ResolveSim(mission, controller, settings, apf, plant);
        MonteCarloOptions o;
        o.controller = s.controller;
        o.plant = s.plant;
        o.runs = runs;
        o.seed = seed;
        o.threads = threads;
        if (!uncertainty.empty()) o.uncertainty = LoadUncertainty(uncertainty);
        std::atomic<bool> stop{false};
        o.stop = &stop;
        return SummaryDict(RunInterruptible([&] { return RunMonteCarlo(s.mission, o); }, stop));
      },
      py::arg("mission"), py::arg("controller") = py::none(), py::arg("runs") = 100,
      py::arg("seed") = 1, py::arg("plant") = py::none(), py::arg("uncertainty") = "",
      py::arg("threads") = 0, py::arg("settings") = py::none(), py::arg("apf") = py::none(),
      "Monte-Carlo robustness runs as `ugv montecarlo` (uncertainty: a YAML, default the "
      "built-in ranges); the summary as a dict with every run's metrics in per_run.");
  m.def("mission_names", &BuiltinMissionNames, "The built-in missions.");
}

}  // namespace ugv::python
