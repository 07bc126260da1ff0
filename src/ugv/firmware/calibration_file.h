#pragma once
// The magnetometer calibration file of the storage (docs/firmware.md,
// "Magnetometer calibration"): the fit the firmware uses, as JSON, written
// after a calibration and read at every start (mag_calibrator.h). Pure text
// conversion: no storage access here.

#include <optional>
#include <string>
#include <string_view>

#include "ugv/navigation/mag_calibration.h"

namespace ugv::firmware {

/// File of the magnetometer calibration in the storage.
inline constexpr const char* kCalibrationFile = "mag_calibration.json";

/// The file's text for `fit`: the calibration (hard iron, soft-iron correction,
/// field) and, for the reader, the fit's quality (residual, coverage, samples).
std::string CalibrationToJson(const MagFitResult& fit);

/// Parses the file; nullopt (with the reason, naming the file and the field) when
/// malformed: not a JSON object, a field missing or not finite, a singular correction.
std::optional<MagCalibration> CalibrationFromJson(std::string_view text, std::string* reason);

}  // namespace ugv::firmware
