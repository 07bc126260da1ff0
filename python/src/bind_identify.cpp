// identify(): the request `ugv identify` makes (IdentifyRequest, the same option
// table and defaults), fitted by the library call Identify, the result an object.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "common.h"
#include "models.h"
#include "ugv/core/error.h"
#include "ugv/sysid/identify.h"

namespace ugv::python {
namespace {

struct PyIdentifyResult {
  IdentifyResult result;  // its model moved into `model`
  PyModel model;
};

// An option's text as the command line would give it: a flag "", a list
// comma-separated, a number or word as written.
std::optional<std::string> OptionText(const py::handle& v) {
  if (v.is_none()) return std::nullopt;
  if (py::isinstance<py::bool_>(v)) {
    if (!v.cast<bool>()) return std::nullopt;
    return std::string();
  }
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::string s;
    for (const auto& item : v) s += (s.empty() ? "" : ",") + py::str(item).cast<std::string>();
    return s;
  }
  return py::str(v).cast<std::string>();
}

// Keyword arguments to the request's options: max_iterations -> "max-iterations".
std::map<std::string, std::string> OptionsFrom(const py::kwargs& kwargs) {
  std::map<std::string, std::string> out;
  for (const auto& [key, value] : kwargs) {
    std::string name = key.cast<std::string>();
    for (char& c : name)
      if (c == '_') c = '-';
    if (const auto text = OptionText(value)) out[name] = *text;
  }
  return out;
}

PyIdentifyResult Fit(RoleSplit& data, const py::object& model, const std::string& command,
                     const std::string& data_path, const py::kwargs& kwargs) {
  IdentifyRequest r;
  r.family = model.is_none() ? std::string() : model.cast<std::string>();
  r.options = OptionsFrom(kwargs);
  r.command_line = command;
  r.data_path = data_path;
  r.Validate();  // before the data are lent to the request
  std::atomic<bool> stop{false};
  r.interrupt = &stop;
  // The data are lent to the request (moved in and back), not copied.
  r.data = std::move(data);
  struct Return {
    RoleSplit& to;
    RoleSplit& from;
    ~Return() { to = std::move(from); }
  } give_back{data, r.data};
  PyIdentifyResult out{RunInterruptible([&] { return Identify(r); }, stop), {}};
  out.model.model = std::shared_ptr<const IdentifiedModel>(std::move(out.result.model));
  out.model.provenance = out.result.provenance;
  return out;
}

py::object MetricsOrNone(const std::optional<DatasetMetrics>& m) {
  return m ? ToPython(MetricsToJson(*m)) : py::object(py::none());
}

}  // namespace

void BindIdentify(py::module_& m) {
  py::class_<PyIdentifyResult>(m, "IdentifyResult", "What identify() returns.")
      .def_readonly("model", &PyIdentifyResult::model)
      .def_property_readonly("family", [](const PyIdentifyResult& r) { return r.result.family; })
      .def_property_readonly(
          "estimation",
          [](const PyIdentifyResult& r) { return ToPython(MetricsToJson(r.result.estimation)); },
          "Fits and errors on the estimation data (dict).")
      .def_property_readonly(
          "validation",
          [](const PyIdentifyResult& r) { return MetricsOrNone(r.result.validation); },
          "The same on the validation data, None without it.")
      .def_property_readonly(
          "residuals",
          [](const PyIdentifyResult& r) { return ToPython(r.result.ReportJson()["residuals"]); },
          "Residual whiteness and input-correlation tests (dict).")
      .def_property_readonly(
          "summary", [](const PyIdentifyResult& r) { return ToPython(r.result.summary); },
          "The family's report (the \"model\" object of `ugv identify --json`).")
      .def_property_readonly(
          "choice",
          [](const PyIdentifyResult& r) -> py::object {
            if (!r.result.summary.contains("auto")) return py::none();
            return ToPython(r.result.summary["auto"]);
          },
          "The automatic choice's table (candidates, held-out block fits, scores), or None.")
      .def_property_readonly("fit_time_s",
                             [](const PyIdentifyResult& r) { return r.result.fit_time_s; })
      .def(
          "report", [](const PyIdentifyResult& r) { return ToPython(r.result.ReportJson()); },
          "The object `ugv identify --json` prints.")
      .def(
          "text", [](const PyIdentifyResult& r) { return r.result.ReportText(); },
          "The report `ugv identify` prints.")
      .def(
          "save",
          [](const PyIdentifyResult& r, const std::string& path) {
            r.model.model->Save(path, r.model.provenance);
          },
          py::arg("path"), "Writes the model file, as `ugv identify --out` does.");
  m.def("identify", &Fit, py::arg("data"), py::arg("model") = py::none(), py::arg("command") = "",
        py::arg("data_path") = "",
        "Identifies a model from Data (data_from_arrays, load_data) with the request and "
        "defaults of `ugv identify`: `model` is --model (None: implied by the options, else "
        "the automatic choice), every other keyword an option of the family (units=10, "
        "nonlinearity='sigmoidnet', na=[2], max_iterations=0; True for a flag). `command` and "
        "`data_path` are recorded in the model file's provenance.");
  m.def(
      "identify_options",
      [] {
        py::list l;
        for (const IdentifyOption& o : AllIdentifyOptions())
          l.append(py::dict(py::arg("name") = o.name, py::arg("default") = o.default_text,
                            py::arg("help") = o.help));
        return l;
      },
      "Every option identify() accepts (name, default, help), as `ugv identify --help` lists.");
}

}  // namespace ugv::python
