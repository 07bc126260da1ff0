// Identified models: load and save the command line's model files, free runs
// (simulate) and one-step predictions (predict) on arrays, scores on data, and
// the model as a plant stepped sample by sample.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "common.h"
#include "models.h"
#include "ugv/core/error.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/model_file.h"

namespace ugv::python {
namespace {

// One experiment of the model's channels from arrays; y absent: the system at
// rest before the data (zero initial outputs).
Experiment ExperimentFor(const IdentifiedModel& model, const py::handle& u, const py::handle& y) {
  Experiment e;
  e.name = "arrays";
  e.u = MatrixFromArray(u, "u", static_cast<Eigen::Index>(model.inputs().size()));
  const auto ny = static_cast<Eigen::Index>(model.outputs().size());
  if (y.is_none()) {
    e.y = Eigen::MatrixXd::Zero(e.u.rows(), ny);
  } else {
    e.y = MatrixFromArray(y, "y", ny);
    if (e.y.rows() != e.u.rows())
      throw InputError(
          fmt::format("u and y: {} and {} samples (they must be equal)", e.u.rows(), e.y.rows()));
  }
  return e;
}

ModelRuns RunReleased(const PyModel& m, const Experiment& e) {
  std::atomic<bool> stop{false};  // a run has no stop hook: Ctrl-C waits for it
  return RunInterruptible([&] { return m.model->Run(e); }, stop);
}

py::list Names(const std::vector<Channel>& cs) {
  py::list l;
  for (const auto& c : cs) l.append(c.name);
  return l;
}

PyModel Load(const std::string& path) {
  const nlohmann::json j = ReadModelJson(path);
  PyModel m;
  try {
    m.model = IdentifiedModelFromJson(j, path);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: malformed model file: {}", path, e.what()));
  }
  if (j.contains("provenance")) m.provenance = j["provenance"];
  return m;
}

void BindPlant(py::module_& m) {
  py::class_<PlantModel>(m, "Plant",
                         "PWM (left, right) in us -> wheel speeds (left, right) in rad/s, one "
                         "sample per step (zero-order hold).")
      .def(
          "step",
          [](PlantModel& p, double left_us, double right_us) {
            const WheelSpeeds w = p.Step({left_us, right_us});
            return py::make_tuple(w.left_rad_s, w.right_rad_s);
          },
          py::arg("pwm_left_us"), py::arg("pwm_right_us"),
          "Holds the command for one sample; returns (omega_left_rad_s, omega_right_rad_s).")
      .def("reset", &PlantModel::Reset, "Back to rest.")
      .def_property_readonly("sample_time_s", &PlantModel::sample_time_s)
      .def_property_readonly("description", &PlantModel::Describe);
}

}  // namespace

void BindModels(py::module_& m) {
  BindPlant(m);
  py::class_<PyModel>(m, "Model", "An identified model (any family) and its model file.")
      .def_static("load", &Load, py::arg("path"),
                  "Reads a model file of `ugv identify` (any structure).")
      .def(
          "save",
          [](const PyModel& p, const std::string& path) { p.model->Save(path, p.provenance); },
          py::arg("path"), "Writes the model file (atomically), readable by every ugv command.")
      .def(
          "simulate",
          [](const PyModel& p, const py::object& u, const py::object& y) {
            return ArrayOwning(std::move(RunReleased(p, ExperimentFor(*p.model, u, y)).simulated));
          },
          py::arg("u"), py::arg("y") = py::none(),
          "The free run on inputs u (N, nu) -> (N, ny). y, when given, supplies the initial "
          "outputs (the first initial_samples rows); else the system starts at rest.")
      .def(
          "predict",
          [](const PyModel& p, const py::object& u, const py::object& y) {
            return ArrayOwning(std::move(RunReleased(p, ExperimentFor(*p.model, u, y)).predicted));
          },
          py::arg("u"), py::arg("y"),
          "One-step-ahead predictions from measured u (N, nu) and y (N, ny) -> (N, ny) (an "
          "output-error model: its free run).")
      .def(
          "evaluate",
          [](const PyModel& p, const Dataset& data) {
            return ToPython(MetricsToJson(p.model->Evaluate(data)));
          },
          py::arg("data"), "Fits, RMSE, NRMSE, FPE and bounded-run flags on a dataset (a dict).")
      .def(
          "plant", [](const PyModel& p) { return p.model->MakePlant(); },
          "The model as a plant at rest (channels must be a plant's: PWM in, wheel speeds out).")
      .def_property_readonly("structure", [](const PyModel& p) { return p.model->structure(); })
      .def_property_readonly("description", [](const PyModel& p) { return p.model->Describe(); })
      .def_property_readonly("num_parameters",
                             [](const PyModel& p) { return p.model->num_parameters(); })
      .def_property_readonly("sample_time_s",
                             [](const PyModel& p) { return p.model->sample_time_s(); })
      .def_property_readonly("initial_samples",
                             [](const PyModel& p) { return p.model->initial_samples(); })
      .def_property_readonly("inputs", [](const PyModel& p) { return Names(p.model->inputs()); })
      .def_property_readonly("outputs", [](const PyModel& p) { return Names(p.model->outputs()); })
      .def_property_readonly("provenance", [](const PyModel& p) { return ToPython(p.provenance); })
      .def(
          "to_json", [](const PyModel& p) { return ToPython(p.model->ToJson(p.provenance)); },
          "The model file's content as a dict.")
      .def("__repr__",
           [](const PyModel& p) { return fmt::format("<ugv.Model {}>", p.model->Describe()); });
}

}  // namespace ugv::python
