#pragma once
// Shared by the binding files of the Python module: numpy arrays to and from the
// library's Eigen matrices, JSON to Python objects, and long calls run with the
// GIL released and interruptible by Ctrl-C.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <future>
#include <nlohmann/json.hpp>
#include <string>

namespace ugv::python {

namespace py = pybind11;

/// A float64 array of shape (N,) or (N, cols) copied into the library's
/// column-major matrix in one pass (no intermediate array). `what` names the
/// argument in errors: TypeError for another dtype or a non-array, ugv.InputError
/// for a wrong shape, an empty array or (unless `allow_nonfinite`) NaN / inf.
/// `cols` < 0 accepts any number of columns.
Eigen::MatrixXd MatrixFromArray(const py::handle& obj, const std::string& what,
                                Eigen::Index cols = -1, bool allow_nonfinite = false);

/// A read-write view of `m` (no copy) kept alive by `owner`: shape (rows, cols),
/// column-major strides, so np.shares_memory holds between two views.
py::array ViewOf(Eigen::MatrixXd& m, const py::handle& owner);

/// `m` moved into an array that owns it (no copy of the elements).
py::array ArrayOwning(Eigen::MatrixXd&& m);

/// The JSON as Python objects (dict, list, float, int, str, bool, None).
py::object ToPython(const nlohmann::json& j);
/// A Python object (dict, list, number, str, bool, None) as JSON.
nlohmann::json FromPython(const py::handle& obj);

/// Runs `fn` on a worker thread with the GIL released, checking for signals on
/// the calling thread every 50 ms. On Ctrl-C (a pending KeyboardInterrupt) it
/// sets `stop`, waits for `fn` to return (the library stops at its next check)
/// and raises the KeyboardInterrupt; otherwise it returns what `fn` returned
/// or rethrows what it threw.
template <class F>
auto RunInterruptible(F&& fn, std::atomic<bool>& stop) -> decltype(fn()) {
  auto done = std::async(std::launch::async, std::forward<F>(fn));
  for (;;) {
    std::future_status status;
    {
      py::gil_scoped_release release;
      status = done.wait_for(std::chrono::milliseconds(50));
    }
    if (status == std::future_status::ready) return done.get();
    if (PyErr_CheckSignals() != 0) {
      stop = true;
      {
        py::gil_scoped_release release;
        done.wait();
      }
      try {
        done.get();
      } catch (...) {  // the signal's exception is the one to raise
      }
      throw py::error_already_set();
    }
  }
}

/// Registers each part of the module (one file each).
void BindData(py::module_& m);
void BindModels(py::module_& m);
void BindIdentify(py::module_& m);
void BindSim(py::module_& m);
void BindControl(py::module_& m);
void BindTwin(py::module_& m);
void BindFirmware(py::module_& m);

}  // namespace ugv::python
