#include "teleop_summary.h"

#include <fmt/format.h>

#include "ugv/core/angles.h"

namespace ugv::cli {

nlohmann::json DriveSummaryJson(const ::ugv::teleop::TeleopSession& session, bool clean,
                                double duration_s) {
  const client::Telemetry t = session.telemetry();
  const ::ugv::teleop::DriveMeasurement m = session.measurement();
  auto pose = [](const Pose2& p) {
    return nlohmann::json{{"x_m", p.x_m}, {"y_m", p.y_m}, {"psi_rad", p.psi_rad}};
  };
  nlohmann::json j;
  j["ok"] = clean;
  j["drive_duration_s"] = duration_s;
  j["calibrated_magnetometer"] = session.calibrated_now();
  j["armed"] = t.armed;
  j["state"] = t.ModeName();
  j["failsafe_seen"] = t.failure_seen;
  j["failsafe"] = t.failure_text;
  j["statustext"] = t.statustext;
  j["truth"] = m.truth;
  if (m.truth) {
    j["distance_m"] = m.path_m;
    j["forward_m"] = m.forward_m();
    j["max_speed_m_s"] = m.max_speed_m_s;
    j["final_speed_m_s"] = m.final_speed_m_s;
    j["start_pose"] = pose(m.start);
    j["final_pose"] = pose(m.last);
  } else {
    j["distance_m"] = nullptr;
  }
  return j;
}

std::string DriveSummaryText(const ::ugv::teleop::TeleopSession& session) {
  const client::Telemetry t = session.telemetry();
  const ::ugv::teleop::DriveMeasurement m = session.measurement();
  std::string truth = "no UGV_TRUTH received (firmware started with --no-truth?)";
  if (m.truth) {
    truth =
        fmt::format("drove {:.3f} m ({:+.3f} m forward), final pose ({:.3f}, {:.3f}) m, {:.3f} rad",
                    m.path_m, m.forward_m(), m.last.x_m, m.last.y_m, WrapAngle(m.last.psi_rad));
  }
  return fmt::format("{}; {}, {}{}", truth, t.armed ? "armed" : "disarmed", t.ModeName(),
                     t.failure_seen ? fmt::format(", failsafe seen: {}", t.failure_text) : "");
}

}  // namespace ugv::cli
