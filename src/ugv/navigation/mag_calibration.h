#pragma once
// Magnetometer hard- and soft-iron calibration from a rotation in place
// (docs/navigation.md). In the horizontal plane the measured field is
//   m = S b(psi) + h,   |b| = B_h (constant),
// with hard iron h (an offset) and soft iron S (a 2x2 distortion), so the
// samples lie on the ellipse (m - h)^T M (m - h) = 1, M = (S S^T)^-1 / B_h^2.
// The fit is algebraic: the conic a x^2 + b xy + c y^2 + d x + e y + f = 0
// through the samples in the least-squares sense (the eigenvector of the
// smallest eigenvalue of the 6x6 scatter matrix of the conic's monomials, in
// normalised coordinates for conditioning), then
//   Q = [a b/2; b/2 c],  h = -Q^-1 [d e]^T / 2,  M = Q / (h^T Q h - f).
// The correction W = sqrtm(M) / det(M)^(1/4) (det W = 1) maps the ellipse onto
// a circle of radius r = det(M)^(-1/4) (the geometric mean semi-axis), so a
// calibrated reading W (m - h) has a constant norm and its direction is the
// field's. For a symmetric S, W = S^-1 sqrt(det S) exactly; a rotation part of
// S is not observable from a rotation in place (it is a constant heading
// offset, absorbed by the heading reference).
//
// Heading (docs/conventions.md, counter-clockwise): heading = atan2(-m_y, m_x) of the
// calibrated field, the body heading relative to magnetic north.

#include <Eigen/Core>
#include <span>

#include "ugv/core/fixed_text.h"

namespace ugv {

struct MagCalibration {
  Eigen::Vector2d hard_iron_ut = Eigen::Vector2d::Zero();
  Eigen::Matrix2d soft_iron_correction = Eigen::Matrix2d::Identity();  ///< W, det = 1
  double field_ut = 0.0;  ///< radius of the corrected circle

  Eigen::Vector2d Apply(const Eigen::Vector2d& raw_ut) const {
    return soft_iron_correction * (raw_ut - hard_iron_ut);
  }
  double HeadingRad(const Eigen::Vector2d& raw_ut) const;
};

/// Plausibility bounds of a calibration (docs/firmware.md, "Magnetometer
/// calibration"). The Earth's field is at most ~65 µT, its horizontal part at
/// most ~42 µT.
///  - hard iron |h| <= 180 µT: ArduPilot's pre-arm limit on compass offsets
///    (COMPASS_OFFS_MAX, 1800 mGauss); PX4 warns from 130 µT per axis, where a
///    ±190 µT sensor saturates in some directions with the Earth's field on top.
///    Typical offsets on a robot are tens of µT (the twin's: 13 µT).
///  - soft iron W symmetric (the fit's sqrtm(M) is; a rotation is not observable),
///    positive definite (a negative determinant mirrors the headings), det W = 1
///    (the stored form), and its condition number (the raw ellipse's axis ratio) at
///    most 3: soft iron stretches a mounted sensor's field by a few tens of percent
///    (the twin's ratio is 1.2); more means a fit to something other than a turn.
///  - field |W (m - h)| radius between 5 and 100 µT: the horizontal field times
///    the soft-iron scale; below 5 µT (near the magnetic poles) no heading is
///    usable, above 100 µT it is not the Earth's.
struct MagCalibrationBounds {
  static constexpr double kMaxHardIronUt = 180.0;
  static constexpr double kMaxConditionNumber = 3.0;
  static constexpr double kDeterminantTolerance = 0.01;  ///< |det W - 1|
  static constexpr double kMinFieldUt = 5.0, kMaxFieldUt = 100.0;
};

/// Whether `c` is a plausible calibration (MagCalibrationBounds); when not, `why`
/// names the field and its value ("field 'hard_iron_ut' ..."). Allocates nothing.
bool IsPlausible(const MagCalibration& c, FixedText<96>* why);

struct MagFitOptions {
  int min_samples = 20;
  double min_coverage_rad =
      5.0;  ///< angular span the samples must cover around the centre (~286 deg)
};

struct MagFitResult {
  bool ok = false;
  FixedText<96> message;  ///< the reason when !ok
  MagCalibration calibration;
  double rms_residual_ut = 0.0;  ///< RMS of |W (m - h)| - r over the samples
  double coverage_rad = 0.0;
  int samples = 0;
};

/// Fits hard and soft iron to horizontal magnetometer samples [µT]; a fit that is
/// not IsPlausible fails ("implausible fit: field ..."). Allocates
/// nothing (fixed-size matrices, a fixed angular histogram for the coverage), so
/// the firmware runs it after start-up.
MagFitResult FitMagCalibration(std::span<const Eigen::Vector2d> samples_ut,
                               const MagFitOptions& options = {});

}  // namespace ugv
