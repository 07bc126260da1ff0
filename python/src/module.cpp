// The compiled part of the Python package `ugv` (docs/python.md). Each binding
// file wraps one part of the library with the calls the command line makes.

#include <nlohmann/json.hpp>

#include "common.h"
#include "ugv/core/error.h"

PYBIND11_MODULE(_ugv, m) {
  namespace py = pybind11;
  m.doc() =
      "The ugv toolchain from Python: datasets from arrays, identification, models, the "
      "digital twin, missions, controllers and the firmware client (docs/python.md).";
  // The library's one-line messages for bad input, as the command line prints them.
  py::register_exception<ugv::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const nlohmann::json::exception& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  ugv::python::BindData(m);
  ugv::python::BindModels(m);
  ugv::python::BindIdentify(m);
  ugv::python::BindSim(m);
  ugv::python::BindControl(m);
  ugv::python::BindTwin(m);
  ugv::python::BindFirmware(m);
}
