#pragma once
// Planar pose q = (x, y, psi) in the world frame O-xyz (x forward at start,
// y to the left, psi counter-clockwise from x), docs/conventions.md.

#include <cmath>

#include "ugv/core/angles.h"

namespace ugv {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
  friend Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
  double Norm() const { return std::hypot(x, y); }
};

struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double psi_rad = 0.0;  ///< heading, wrapped to (-pi, pi]

  Vec2 Position() const { return {x_m, y_m}; }

  /// Expresses a world-frame vector in this pose's body frame: R(psi)^T v.
  Vec2 WorldToBody(Vec2 v) const {
    const double c = std::cos(psi_rad), s = std::sin(psi_rad);
    return {c * v.x + s * v.y, -s * v.x + c * v.y};
  }
  /// Rotates a body-frame vector into the world frame: R(psi) v.
  Vec2 BodyToWorld(Vec2 v) const {
    const double c = std::cos(psi_rad), s = std::sin(psi_rad);
    return {c * v.x - s * v.y, s * v.x + c * v.y};
  }
};

}  // namespace ugv
