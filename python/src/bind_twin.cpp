// The digital twin (docs/twin.md): stepped by PWM, its truth and sensors, and
// the recording protocol of `ugv record`.

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cmath>

#include "common.h"
#include "ugv/core/error.h"
#include "ugv/model/twin.h"
#include "ugv/sim/recording.h"

namespace ugv::python {
namespace {

py::dict TruthDict(const TwinTruth& t) {
  py::dict d;
  d["time_s"] = t.time_s;
  d["x_m"] = t.pose.x_m;
  d["y_m"] = t.pose.y_m;
  d["psi_rad"] = t.pose.psi_rad;
  d["v_m_s"] = t.twist.v_m_s;
  d["omega_rad_s"] = t.twist.omega_rad_s;
  d["omega_left_rad_s"] = t.wheels.left_rad_s;
  d["omega_right_rad_s"] = t.wheels.right_rad_s;
  d["current_left_a"] = t.current_left_a;
  d["current_right_a"] = t.current_right_a;
  d["supply_v"] = t.supply_v;
  return d;
}

py::dict SensorDict(const TwinSensors& s) {
  py::dict d;
  d["time_s"] = s.time_s;
  d["encoder_left_rad_s"] = s.encoder_speed.left_rad_s;
  d["encoder_right_rad_s"] = s.encoder_speed.right_rad_s;
  d["encoder_left_counts"] = s.encoder_left_counts;
  d["encoder_right_counts"] = s.encoder_right_counts;
  d["gyro_rad_s"] = std::vector<double>(s.gyro_rad_s.data(), s.gyro_rad_s.data() + 3);
  d["accel_m_s2"] = std::vector<double>(s.accel_m_s2.data(), s.accel_m_s2.data() + 3);
  d["mag_ut"] = std::vector<double>(s.mag_ut.data(), s.mag_ut.data() + 3);
  return d;
}

py::array Column(const std::vector<double>& v) {
  Eigen::MatrixXd m =
      Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  return ArrayOwning(std::move(m)).attr("reshape")(-1);
}

py::list Record(std::uint64_t seed, const std::string& twin, const std::string& out, bool overwrite,
                int samples_per_experiment, double max_pwm_us) {
  const TwinParams params = LoadTwinParams(twin.empty() ? DefaultTwinParamsPath() : twin);
  RecordingProtocol protocol;
  if (samples_per_experiment > 0) protocol.samples_per_experiment = samples_per_experiment;
  protocol.max_pwm_us = max_pwm_us;
  std::atomic<bool> stop{false};
  const auto experiments =
      RunInterruptible([&] { return RunRecordingProtocol(params, seed, protocol, &stop); }, stop);
  if (!out.empty()) WriteRecording(out, experiments, params, seed, protocol, overwrite);
  py::list l;
  for (const RecordedExperiment& e : experiments) {
    py::dict d;
    d["name"] = e.name;
    d["kind"] = e.kind;
    d["validation"] = e.validation;
    d["time_s"] = Column(e.time_s);
    d["pwm_left_us"] = Column(e.pwm_left_us);
    d["pwm_right_us"] = Column(e.pwm_right_us);
    d["omega_left_rad_s"] = Column(e.omega_left_rad_s);
    d["omega_right_rad_s"] = Column(e.omega_right_rad_s);
    l.append(d);
  }
  return l;
}

}  // namespace

void BindTwin(py::module_& m) {
  py::class_<DevastatorTwin>(m, "Twin", "The physics digital twin of the robot (docs/twin.md).")
      .def(py::init([](const std::string& params, std::uint64_t seed) {
             return DevastatorTwin(
                 LoadTwinParams(params.empty() ? DefaultTwinParamsPath() : params), seed);
           }),
           py::arg("params") = "", py::arg("seed") = 1,
           "The twin with parameters from a YAML (default config/devastator_twin.yaml) and the "
           "seed of its sensor noise.")
      .def(
          "reset",
          [](DevastatorTwin& t, double x_m, double y_m, double psi_rad) {
            t.Reset({x_m, y_m, psi_rad});
          },
          py::arg("x_m") = 0.0, py::arg("y_m") = 0.0, py::arg("psi_rad") = 0.0)
      .def(
          "step",
          [](DevastatorTwin& t, double left_us, double right_us, double dt_s) {
            if (!(dt_s > 0.0) || !std::isfinite(dt_s) || !std::isfinite(left_us) ||
                !std::isfinite(right_us))
              throw InputError(fmt::format("step: pwm {}, {} us and dt {} s must be finite, dt > 0",
                                           left_us, right_us, dt_s));
            t.Step(left_us, right_us, dt_s);
            return TruthDict(t.truth());
          },
          py::arg("pwm_left_us"), py::arg("pwm_right_us"), py::arg("dt_s") = 0.1,
          "Holds the PWM (us, signed) for dt_s; returns the truth (pose, speeds, currents).")
      .def_property_readonly("truth", [](const DevastatorTwin& t) { return TruthDict(t.truth()); })
      .def_property_readonly("sensors",
                             [](const DevastatorTwin& t) { return SensorDict(t.sensors()); });
  m.def("record", &Record, py::arg("seed") = 20240611, py::arg("twin") = "", py::arg("out") = "",
        py::arg("overwrite") = false, py::arg("samples_per_experiment") = 0,
        py::arg("max_pwm_us") = 20000.0,
        "The recording protocol of `ugv record` on the twin: a list of experiments (dicts of "
        "arrays); with `out`, also the CSVs and dataset.yaml (`ugv record --out`).");
}

}  // namespace ugv::python
