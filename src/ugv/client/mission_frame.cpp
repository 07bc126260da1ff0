#include "ugv/client/mission_frame.h"

#include "ugv/core/angles.h"

namespace ugv::client {

MissionFrame::MissionFrame(const Pose2& start, std::optional<double> psi_north_rad)
    : start_(start),
      psi_north_rad_(psi_north_rad.value_or(0.0)),
      fixed_north_(psi_north_rad.has_value()) {}

void MissionFrame::Anchor(const std::optional<Pose2>& truth_now, double heading_now_rad) {
  have_truth_anchor_ = truth_now.has_value();
  if (truth_now) anchor_ = *truth_now;
  if (!fixed_north_) psi_north_rad_ = WrapAngle(start_.psi_rad - heading_now_rad);
}

Pose2 MissionFrame::Truth(const Pose2& p) const {
  if (!have_truth_anchor_) return p;
  // anchor^-1 (+) p: p relative to the anchor pose; then placed at the start pose.
  const Vec2 rel = anchor_.WorldToBody(p.Position() - anchor_.Position());
  const Vec2 w = start_.BodyToWorld(rel);
  return {start_.x_m + w.x, start_.y_m + w.y,
          WrapAngle(start_.psi_rad + p.psi_rad - anchor_.psi_rad)};
}

double MissionFrame::Heading(double heading_rad) const {
  return WrapAngle(heading_rad + psi_north_rad_);
}

}  // namespace ugv::client
