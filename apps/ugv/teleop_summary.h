#pragma once
// The end-of-run summary of `ugv teleop` (keyboard and gamepad): what the
// firmware last said and what the twin's truth measured of the drive, as one
// JSON object (--json) or one line.

#include <nlohmann/json.hpp>
#include <string>

#include "ugv/teleop/teleop_session.h"

namespace ugv::cli {

/// ok, drive_duration_s, calibrated_magnetometer, armed, state, failsafe_seen,
/// failsafe, statustext, truth, distance_m, forward_m, max/final speed, poses.
nlohmann::json DriveSummaryJson(const ::ugv::teleop::TeleopSession& session, bool clean,
                                double duration_s);
/// "drove X m (+Y m forward), final pose (...); disarmed, SYS_SAFE[, failsafe seen: ...]".
std::string DriveSummaryText(const ::ugv::teleop::TeleopSession& session);

}  // namespace ugv::cli
