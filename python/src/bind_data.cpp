// Datasets: experiments from numpy arrays, datasets of named channels, and the
// estimation / validation split identification takes, from arrays or from the
// files the command line reads (LoadDataSource).

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>

#include "common.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/data_source.h"

namespace ugv::python {
namespace {

// A channel from "name" or ("name", "unit").
Channel ChannelFrom(const py::handle& h) {
  if (py::isinstance<py::str>(h)) return {h.cast<std::string>(), ""};
  const auto t = h.cast<std::pair<std::string, std::string>>();
  return {t.first, t.second};
}

std::vector<Channel> ChannelsFrom(const py::object& names, Eigen::Index count, const char* stem) {
  std::vector<Channel> out;
  if (names.is_none()) {
    for (Eigen::Index i = 0; i < count; ++i) out.push_back({fmt::format("{}{}", stem, i + 1), ""});
    return out;
  }
  for (const auto& h : names) out.push_back(ChannelFrom(h));
  return out;
}

py::list ChannelList(const std::vector<Channel>& channels) {
  py::list l;
  for (const auto& c : channels) l.append(c.name);
  return l;
}

// One array, or a list of arrays (one per experiment).
std::vector<py::object> Parts(const py::object& arrays) {
  std::vector<py::object> out;
  if (py::isinstance<py::list>(arrays) || py::isinstance<py::tuple>(arrays)) {
    for (const auto& h : arrays) out.push_back(py::reinterpret_borrow<py::object>(h));
  } else {
    out.push_back(arrays);
  }
  return out;
}

Dataset DatasetFromArrays(const py::object& u, const py::object& y, double ts,
                          const py::object& inputs, const py::object& outputs,
                          const py::object& names, const std::string& role) {
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw InputError(fmt::format("sample_time_s: {} is not a positive number of seconds", ts));
  const auto us = Parts(u), ys = Parts(y);
  if (us.size() != ys.size())
    throw InputError(fmt::format("{} input arrays but {} output arrays", us.size(), ys.size()));
  std::vector<std::string> experiment_names;
  if (!names.is_none()) experiment_names = names.cast<std::vector<std::string>>();
  if (!experiment_names.empty() && experiment_names.size() != us.size())
    throw InputError(
        fmt::format("names: {} names for {} experiments", experiment_names.size(), us.size()));
  Dataset d;
  for (std::size_t i = 0; i < us.size(); ++i) {
    const std::string name = experiment_names.empty()
                                 ? (us.size() == 1 ? role : fmt::format("{}{}", role, i + 1))
                                 : experiment_names[i];
    Experiment e;
    e.name = name;
    e.u = MatrixFromArray(us[i], name + ": u");
    e.y = MatrixFromArray(ys[i], name + ": y");
    if (i == 0)
      d = Dataset(ts, ChannelsFrom(inputs, e.u.cols(), "u"),
                  ChannelsFrom(outputs, e.y.cols(), "y"));
    if (e.u.rows() != e.y.rows())
      throw InputError(
          fmt::format("{}: {} input samples but {} output samples", name, e.u.rows(), e.y.rows()));
    d.Add(std::move(e));  // moved, not copied
  }
  return d;
}

Preprocessing PreprocessingOf(const std::string& detrend, double lowpass_hz, double clip_outliers) {
  Preprocessing p;
  p.detrend = ParseDetrend(detrend, "detrend");
  p.lowpass_hz = lowpass_hz;
  p.clip_outliers = clip_outliers;
  return p;
}

DataSource::Names ArrayNames() {
  DataSource::Names n;
  n.path = "estimation data";
  n.val_path = "validation data";
  return n;
}

void BindExperimentAndDataset(py::module_& m) {
  py::class_<Experiment>(m, "Experiment", "One experiment: inputs u (N x nu), outputs y (N x ny).")
      .def_readonly("name", &Experiment::name)
      .def_readonly("kind", &Experiment::kind)
      .def_readonly("start_time_s", &Experiment::start_time_s)
      .def_property_readonly("samples", &Experiment::samples)
      .def_property_readonly(
          "u", [](py::object self) { return ViewOf(self.cast<Experiment&>().u, self); },
          "The inputs, a view of the library's storage (no copy), shape (N, nu).")
      .def_property_readonly(
          "y", [](py::object self) { return ViewOf(self.cast<Experiment&>().y, self); },
          "The outputs, a view of the library's storage (no copy), shape (N, ny).");
  py::class_<Dataset>(m, "Dataset",
                      "Experiments with named channels and one sample time (docs/data.md).")
      .def_static("from_arrays", &DatasetFromArrays, py::arg("u"), py::arg("y"),
                  py::arg("sample_time_s"), py::arg("inputs") = py::none(),
                  py::arg("outputs") = py::none(), py::arg("names") = py::none(),
                  py::arg("role") = "experiment",
                  "A dataset from float64 arrays u (N, nu) and y (N, ny), or lists of them (one "
                  "experiment each). Channels are names or (name, unit) pairs; default u1.., y1...")
      .def_property_readonly("sample_time_s", &Dataset::sample_time_s)
      .def_property_readonly("inputs", [](const Dataset& d) { return ChannelList(d.inputs()); })
      .def_property_readonly("outputs", [](const Dataset& d) { return ChannelList(d.outputs()); })
      .def_property_readonly(
          "experiments",
          [](py::object self) {
            py::list l;
            for (const Experiment& e : self.cast<Dataset&>().experiments())
              l.append(py::cast(&e, py::return_value_policy::reference_internal, self));
            return l;
          },
          "The experiments (views into this dataset).")
      .def("__len__", [](const Dataset& d) { return d.experiments().size(); })
      .def_property_readonly("total_samples", &Dataset::TotalSamples)
      .def("summary", &Dataset::Summary)
      .def("__repr__", [](const Dataset& d) {
        return fmt::format("<ugv.Dataset: {} experiments, {} samples, Ts {:g} s>",
                           d.experiments().size(), d.TotalSamples(), d.sample_time_s());
      });
}

}  // namespace

void BindData(py::module_& m) {
  BindExperimentAndDataset(m);
  py::class_<RoleSplit>(m, "Data",
                        "Estimation and validation data, preprocessed: what identify() takes.")
      .def(py::init([](Dataset estimation, std::optional<Dataset> validation,
                       const std::string& detrend, double lowpass_hz, double clip_outliers) {
             Dataset val = validation ? std::move(*validation)
                                      : Dataset(estimation.sample_time_s(), estimation.inputs(),
                                                estimation.outputs());
             return PrepareDataSource(std::move(estimation), std::move(val),
                                      PreprocessingOf(detrend, lowpass_hz, clip_outliers),
                                      ArrayNames());
           }),
           py::arg("estimation"), py::arg("validation") = py::none(), py::arg("detrend") = "none",
           py::arg("lowpass_hz") = 0.0, py::arg("clip_outliers") = 0.0,
           "Checked and preprocessed as the command line treats a CSV file (the datasets are "
           "copied).")
      .def_readonly("estimation", &RoleSplit::estimation)
      .def_readonly("validation", &RoleSplit::validation)
      .def_property_readonly("preprocessing", [](const RoleSplit& s) {
        return ToPython(PreprocessingToJson(s.preprocessing));
      });
  m.def(
      "data_from_arrays",
      [](const py::object& u, const py::object& y, double ts, const py::object& val_u,
         const py::object& val_y, const py::object& inputs, const py::object& outputs,
         const std::string& detrend, double lowpass_hz, double clip_outliers,
         const py::object& names, const py::object& val_names) {
        Dataset est = DatasetFromArrays(u, y, ts, inputs, outputs, names, "estimation");
        Dataset val(ts, est.inputs(), est.outputs());
        if (val_u.is_none() != val_y.is_none())
          throw InputError("val_u/val_y: give both validation arrays or neither");
        if (!val_u.is_none())
          val = DatasetFromArrays(val_u, val_y, ts, inputs, outputs, val_names, "validation");
        return PrepareDataSource(std::move(est), std::move(val),
                                 PreprocessingOf(detrend, lowpass_hz, clip_outliers), ArrayNames());
      },
      py::arg("u"), py::arg("y"), py::arg("sample_time_s"), py::arg("val_u") = py::none(),
      py::arg("val_y") = py::none(), py::arg("inputs") = py::none(),
      py::arg("outputs") = py::none(), py::arg("detrend") = "none", py::arg("lowpass_hz") = 0.0,
      py::arg("clip_outliers") = 0.0, py::arg("names") = py::none(),
      py::arg("val_names") = py::none(),
      "Identification data from float64 arrays u (N, nu), y (N, ny), or lists of them (one "
      "experiment each, named by `names`), optionally validation arrays; preprocessed as "
      "`ugv identify` preprocesses a CSV file. Each array is copied once into the library's "
      "storage.");
  m.def(
      "load_data",
      [](const std::string& path, std::vector<std::string> inputs, std::vector<std::string> outputs,
         double ts, const std::string& val_path, std::vector<std::string> val_inputs,
         std::vector<std::string> val_outputs, std::optional<std::string> detrend,
         std::optional<double> lowpass_hz, std::optional<double> clip_outliers) {
        DataSource s;
        s.path = path;
        s.inputs = std::move(inputs);
        s.outputs = std::move(outputs);
        s.sample_time_s = ts;
        s.val_path = val_path;
        s.val_inputs = std::move(val_inputs);
        s.val_outputs = std::move(val_outputs);
        if (detrend) s.preprocess.detrend = ParseDetrend(*detrend, "detrend");
        if (lowpass_hz) s.preprocess.lowpass_hz = *lowpass_hz;
        if (clip_outliers) s.preprocess.clip_outliers = *clip_outliers;
        s.preprocess_given = {detrend.has_value(), lowpass_hz.has_value(),
                              clip_outliers.has_value()};
        s.names.sample_time_s = "sample_time_s";
        return LoadDataSource(s);
      },
      py::arg("path"), py::arg("inputs") = std::vector<std::string>{},
      py::arg("outputs") = std::vector<std::string>{}, py::arg("sample_time_s") = 0.0,
      py::arg("val_path") = "", py::arg("val_inputs") = std::vector<std::string>{},
      py::arg("val_outputs") = std::vector<std::string>{}, py::arg("detrend") = py::none(),
      py::arg("lowpass_hz") = py::none(), py::arg("clip_outliers") = py::none(),
      "Identification data from the files `ugv identify --data` reads: a dataset.yaml "
      "manifest, or CSV / .mat columns (with a validation file).");
}

}  // namespace ugv::python
