#include "common.h"

#include <fmt/format.h>

#include <cstring>

#include "ugv/core/error.h"

namespace ugv::python {

Eigen::MatrixXd MatrixFromArray(const py::handle& obj, const std::string& what, Eigen::Index cols,
                                bool allow_nonfinite) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(
        fmt::format("{}: expected a numpy array of float64, got {}", what,
                    py::str(py::type::of(obj).attr("__name__")).cast<std::string>()));
  const auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<double>()))
    throw py::type_error(fmt::format(
        "{}: dtype {} where float64 is needed (convert it first, e.g. with .astype(float))", what,
        py::str(a.dtype()).cast<std::string>()));
  if (a.ndim() != 1 && a.ndim() != 2)
    throw InputError(
        fmt::format("{}: {} dimensions where (samples,) or (samples, channels) is "
                    "needed",
                    what, a.ndim()));
  const Eigen::Index rows = a.shape(0);
  const Eigen::Index n = a.ndim() == 2 ? a.shape(1) : 1;
  if (cols >= 0 && n != cols)
    throw InputError(fmt::format("{}: {} columns where {} are needed (shape (samples, {}))", what,
                                 n, cols, cols));
  if (rows == 0 || n == 0) throw InputError(fmt::format("{}: an empty array", what));
  const auto sz = static_cast<py::ssize_t>(sizeof(double));
  const py::ssize_t s0 = a.strides(0), s1 = a.ndim() == 2 ? a.strides(1) : sz;
  if (s0 % sz != 0 || s1 % sz != 0)
    throw InputError(fmt::format("{}: strides not a multiple of 8 bytes (copy it first)", what));
  using Strided =
      Eigen::Map<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;
  const Strided view(static_cast<const double*>(a.data()), rows, n,
                     Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(s1 / sz, s0 / sz));
  Eigen::MatrixXd m = view;  // the one copy, into the library's layout
  if (!allow_nonfinite && !m.allFinite()) {
    Eigen::Index r = 0, c = 0;
    (m.array().isFinite() == false).cast<int>().maxCoeff(&r, &c);
    throw InputError(
        fmt::format("{}: a non-finite value ({}) at sample {}, channel {}", what, m(r, c), r, c));
  }
  return m;
}

py::array ViewOf(Eigen::MatrixXd& m, const py::handle& owner) {
  const auto sz = static_cast<py::ssize_t>(sizeof(double));
  return py::array(py::dtype::of<double>(), {m.rows(), m.cols()}, {sz, sz * m.rows()}, m.data(),
                   owner);
}

py::array ArrayOwning(Eigen::MatrixXd&& m) {
  auto* held = new Eigen::MatrixXd(std::move(m));
  py::capsule owner(held, [](void* p) { delete static_cast<Eigen::MatrixXd*>(p); });
  return ViewOf(*held, owner);
}

py::object ToPython(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

nlohmann::json FromPython(const py::handle& obj) {
  return nlohmann::json::parse(py::module_::import("json").attr("dumps")(obj).cast<std::string>());
}

}  // namespace ugv::python
