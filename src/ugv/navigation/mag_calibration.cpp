#include "ugv/navigation/mag_calibration.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace ugv {

double MagCalibration::HeadingRad(const Eigen::Vector2d& raw_ut) const {
  const Eigen::Vector2d m = Apply(raw_ut);
  return std::atan2(-m.y(), m.x());
}

namespace {

/// Largest angular gap between consecutive sample directions, as covered span.
double Coverage(std::span<const Eigen::Vector2d> s, const Eigen::Vector2d& c) {
  std::vector<double> a;
  a.reserve(s.size());
  for (const auto& p : s) a.push_back(std::atan2(p.y() - c.y(), p.x() - c.x()));
  std::sort(a.begin(), a.end());
  double gap = a.front() + 2 * std::numbers::pi - a.back();
  for (std::size_t i = 1; i < a.size(); ++i) gap = std::max(gap, a[i] - a[i - 1]);
  return 2 * std::numbers::pi - gap;
}

}  // namespace

MagFitResult FitMagCalibration(std::span<const Eigen::Vector2d> samples,
                               const MagFitOptions& options) {
  MagFitResult r;
  r.samples = static_cast<int>(samples.size());
  if (r.samples < options.min_samples) {
    r.message = fmt::format("{} samples, at least {} needed", r.samples, options.min_samples);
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
  Eigen::MatrixXd design(samples.size(), 6);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector2d u = (samples[i] - mean) / scale;
    design.row(static_cast<Eigen::Index>(i)) << u.x() * u.x(), u.x() * u.y(), u.y() * u.y(), u.x(), u.y(), 1.0;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(design, Eigen::ComputeFullV);
  Eigen::VectorXd th = svd.matrixV().col(5);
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
    r.message = fmt::format("rotation covered only {:.0f} deg, at least {:.0f} deg needed",
                            r.coverage_rad * 180 / std::numbers::pi,
                            options.min_coverage_rad * 180 / std::numbers::pi);
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace ugv
