#include "ugv/firmware/calibration_file.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

namespace ugv::firmware {

std::string CalibrationToJson(const MagFitResult& fit) {
  const MagCalibration& c = fit.calibration;
  nlohmann::json j;
  j["hard_iron_ut"] = {c.hard_iron_ut.x(), c.hard_iron_ut.y()};
  j["soft_iron_correction"] = {c.soft_iron_correction(0, 0), c.soft_iron_correction(0, 1),
                               c.soft_iron_correction(1, 0), c.soft_iron_correction(1, 1)};
  j["field_ut"] = c.field_ut;
  j["rms_residual_ut"] = fit.rms_residual_ut;
  j["coverage_deg"] = fit.coverage_rad * 180.0 / std::numbers::pi;
  j["samples"] = fit.samples;
  return j.dump(2) + "\n";
}

std::optional<MagCalibration> CalibrationFromJson(std::string_view text, std::string* reason) {
  // No exceptions (the microcontroller build has none): a parse error is a discarded value.
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  auto fail = [&](const std::string& why) -> std::optional<MagCalibration> {
    if (reason) *reason = fmt::format("{}: {}", kCalibrationFile, why);
    return std::nullopt;
  };
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  auto numbers = [&](const char* key, std::size_t n, double* out) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) return false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!j[key][i].is_number()) return false;
      out[i] = j[key][i].get<double>();
      if (!std::isfinite(out[i])) return false;
    }
    return true;
  };
  double h[2], w[4], r[1];
  if (!numbers("hard_iron_ut", 2, h)) {
    return fail("field 'hard_iron_ut' must be 2 finite numbers");
  }
  if (!numbers("soft_iron_correction", 4, w)) {
    return fail("field 'soft_iron_correction' must be 4 finite numbers");
  }
  if (!j.contains("field_ut") || !j["field_ut"].is_number()) {
    return fail("field 'field_ut' missing");
  }
  r[0] = j["field_ut"].get<double>();
  MagCalibration c;
  c.hard_iron_ut = {h[0], h[1]};
  c.soft_iron_correction << w[0], w[1], w[2], w[3];
  c.field_ut = r[0];
  // A singular correction would map every reading onto a line: no heading.
  if (!(std::abs(c.soft_iron_correction.determinant()) > 1e-6)) {
    return fail("field 'soft_iron_correction' is singular");
  }
  // The file is refused as the calibrator would refuse its fit (mag_calibration.h).
  FixedText<96> why;
  if (!IsPlausible(c, &why)) return fail(fmt::format("implausible calibration: {}", why.view()));
  return c;
}

}  // namespace ugv::firmware
