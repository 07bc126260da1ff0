#include "ugv/navigation/mag_calibration.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace ugv {

double MagCalibration::HeadingRad(const Eigen::Vector2d& raw_ut) const {
  const Eigen::Vector2d m = Apply(raw_ut);
  return std::atan2(-m.y(), m.x());
}

bool IsPlausible(const MagCalibration& c, FixedText<96>* why) {
  using B = MagCalibrationBounds;
  FixedText<96> local;
  FixedText<96>& w = why ? *why : local;
  const Eigen::Matrix2d& m = c.soft_iron_correction;
  if (!c.hard_iron_ut.allFinite() || !m.allFinite() || !std::isfinite(c.field_ut)) {
    w = "a field is not a finite number";
    return false;
  }
  const double offset = std::hypot(c.hard_iron_ut.x(), c.hard_iron_ut.y());
  if (!(offset <= B::kMaxHardIronUt)) {
    w.Format("field 'hard_iron_ut' ({:g}, {:g}) uT is {:.4g} uT from zero, above {:g} uT",
             c.hard_iron_ut.x(), c.hard_iron_ut.y(), offset, B::kMaxHardIronUt);
    return false;
  }
  const double scale = m.cwiseAbs().maxCoeff();
  if (!(std::abs(m(0, 1) - m(1, 0)) <= 1e-6 * scale)) {
    w.Format("field 'soft_iron_correction' is not symmetric ({:g} vs {:g})", m(0, 1), m(1, 0));
    return false;
  }
  const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(m).eigenvalues();
  if (!(eig.minCoeff() > 0.0)) {
    w.Format("field 'soft_iron_correction' is not positive definite (determinant {:.4g})",
             m.determinant());
    return false;
  }
  if (!(eig.maxCoeff() <= B::kMaxConditionNumber * eig.minCoeff())) {
    w.Format("field 'soft_iron_correction' has condition number {:.4g}, above {:g}",
             eig.maxCoeff() / eig.minCoeff(), B::kMaxConditionNumber);
    return false;
  }
  if (!(std::abs(m.determinant() - 1.0) <= B::kDeterminantTolerance)) {
    w.Format("field 'soft_iron_correction' has determinant {:.6g}, not 1", m.determinant());
    return false;
  }
  if (!(c.field_ut >= B::kMinFieldUt && c.field_ut <= B::kMaxFieldUt)) {
    w.Format("field 'field_ut' {:g} uT is outside {:g} .. {:g} uT", c.field_ut, B::kMinFieldUt,
             B::kMaxFieldUt);
    return false;
  }
  return true;
}

namespace {

/// The angular span the sample directions cover around `c`: 2 pi minus the largest
/// gap between consecutive directions. Directions go into kBins sectors, each
/// keeping its smallest and largest angle, so every gap wider than a sector
/// (2.8 deg) is found exactly; narrower ones only inside a sector are not, which
/// leaves the coverage within 2.8 deg of full and never near a threshold.
double Coverage(std::span<const Eigen::Vector2d> s, const Eigen::Vector2d& c) {
  constexpr int kBins = 128;
  constexpr double kTwoPi = 2 * std::numbers::pi;
  std::array<float, kBins> lo, hi;
  lo.fill(1e9f);
  hi.fill(-1e9f);
  for (const auto& p : s) {
    // Single precision is plenty for a span compared with a threshold, and is the
    // microcontroller's hardware floating point (the double one is software).
    const double a = static_cast<double>(std::atan2(static_cast<float>(p.y() - c.y()),
                                                    static_cast<float>(p.x() - c.x()))) +
                     std::numbers::pi;  // [0, 2 pi]
    const int b = std::clamp(static_cast<int>(a / kTwoPi * kBins), 0, kBins - 1);
    lo[static_cast<std::size_t>(b)] =
        std::min(lo[static_cast<std::size_t>(b)], static_cast<float>(a));
    hi[static_cast<std::size_t>(b)] =
        std::max(hi[static_cast<std::size_t>(b)], static_cast<float>(a));
  }
  double gap = 0.0, first = -1.0, last = -1.0;
  for (std::size_t b = 0; b < kBins; ++b) {
    if (lo[b] > hi[b]) continue;  // empty sector
    if (first < 0)
      first = lo[b];
    else
      gap = std::max(gap, static_cast<double>(lo[b]) - last);
    last = hi[b];
  }
  if (first < 0) return 0.0;
  gap = std::max(gap, first + kTwoPi - last);  // across 2 pi
  return kTwoPi - gap;
}

}  // namespace

MagFitResult FitMagCalibration(std::span<const Eigen::Vector2d> samples,
                               const MagFitOptions& options) {
  MagFitResult r;
  r.samples = static_cast<int>(samples.size());
  if (r.samples < options.min_samples) {
    r.message.Format("{} samples, at least {} needed", r.samples, options.min_samples);
    return r;
  }
  for (const auto& p : samples) {
    if (!p.allFinite()) {
      r.message = "non-finite magnetometer sample";
      return r;
    }
  }
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : samples) mean += p;
  mean /= static_cast<double>(samples.size());
  double scale = 0.0;
  for (const auto& p : samples) scale += (p - mean).norm();
  scale /= static_cast<double>(samples.size());
  if (!(scale > 1e-9)) {
    r.message = "samples do not move: no rotation recorded";
    return r;
  }
  // Scatter matrix of the conic's monomials: the least-squares conic is its
  // eigenvector of the smallest eigenvalue (the right singular vector of the
  // design matrix), without storing the design matrix.
  Eigen::Matrix<double, 6, 6> scatter = Eigen::Matrix<double, 6, 6>::Zero();
  for (const auto& p : samples) {
    const Eigen::Vector2d u = (p - mean) / scale;
    Eigen::Matrix<double, 6, 1> d;
    d << u.x() * u.x(), u.x() * u.y(), u.y() * u.y(), u.x(), u.y(), 1.0;
    scatter.noalias() += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> conic(scatter);
  Eigen::Matrix<double, 6, 1> th = conic.eigenvectors().col(0);
  Eigen::Matrix2d q;
  q << th[0], th[1] / 2, th[1] / 2, th[2];
  if (q.determinant() <= 0) {
    r.message = "samples do not lie on an ellipse";
    return r;
  }
  if (q(0, 0) < 0) {
    q = -q;
    th = -th;
  }
  const Eigen::Vector2d center_u = -0.5 * q.inverse() * Eigen::Vector2d(th[3], th[4]);
  const double k = center_u.dot(q * center_u) - th[5];
  if (!(k > 0)) {
    r.message = "degenerate ellipse fit";
    return r;
  }
  const Eigen::Matrix2d m = q / k / (scale * scale);  // back to µT
  const Eigen::Vector2d center = mean + scale * center_u;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m);
  const Eigen::Matrix2d sqrt_m = eig.eigenvectors() * eig.eigenvalues().cwiseSqrt().asDiagonal() *
                                 eig.eigenvectors().transpose();
  const double det_m = m.determinant();
  r.calibration.hard_iron_ut = center;
  r.calibration.soft_iron_correction = sqrt_m / std::pow(det_m, 0.25);
  r.calibration.field_ut = std::pow(det_m, -0.25);
  double ss = 0.0;
  for (const auto& p : samples) {
    const double e = r.calibration.Apply(p).norm() - r.calibration.field_ut;
    ss += e * e;
  }
  r.rms_residual_ut = std::sqrt(ss / static_cast<double>(samples.size()));
  r.coverage_rad = Coverage(samples, center);
  if (r.coverage_rad < options.min_coverage_rad) {
    r.message.Format("rotation covered only {:.0f} deg, at least {:.0f} deg needed",
                     r.coverage_rad * 180 / std::numbers::pi,
                     options.min_coverage_rad * 180 / std::numbers::pi);
    return r;
  }
  FixedText<96> why;
  if (!IsPlausible(r.calibration, &why)) {
    r.message.Format("implausible fit: {}", why.view());
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace ugv
