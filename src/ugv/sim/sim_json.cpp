#include "ugv/sim/sim_json.h"

#include <cmath>

#include "ugv/sim/mission_navigation.h"
#include "ugv/sim/stop_reason.h"

namespace ugv {
namespace {

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json StopReasonJson(const SimMetrics& m) {
  if (m.termination != Termination::kStuck) return nullptr;
  return {{"cause", StopCauseName(m.stop.cause)}, {"text", StopReasonText(m.stop)}};
}

nlohmann::json MetricsJson(const SimMetrics& m) {
  nlohmann::json j;
  j["success"] = m.success;
  j["time_to_goal_s"] = m.success ? nlohmann::json(m.time_s) : nlohmann::json(nullptr);
  j["elapsed_s"] = m.time_s;
  j["path_length_m"] = m.path_length_m;
  j["max_abs_cross_track_m"] = m.max_abs_cross_track_m;
  j["rms_cross_track_m"] = m.rms_cross_track_m;
  j["min_clearance_m"] = NumberOrNull(m.min_clearance_m);
  j["saturation_fraction"] = m.saturation_fraction;
  j["omega_saturation_fraction"] = m.omega_saturation_fraction;
  j["command_total_variation"] = m.command_total_variation;
  j["control_effort_s"] = m.control_effort;
  j["final_distance_m"] = m.final_distance_m;
  j["true_goal_reached"] = m.true_goal_reached;
  j["termination"] = TerminationName(m.termination);
  j["steps"] = m.steps;
  j["escapes"] = m.escapes;
  j["stop_reason"] = StopReasonJson(m);
  if (m.planner) {
    j["planner"] = "grid";
    j["plans"] = m.plans;
    j["planned_length_m"] =
        m.planned_length_m >= 0 ? nlohmann::json(m.planned_length_m) : nlohmann::json(nullptr);
    nlohmann::json rec;
    for (int k = 0; k < kRecoveryKinds; ++k)
      rec[RecoveryName(static_cast<RecoveryKind>(k + 1))] = m.recoveries[k];
    j["recoveries"] = rec;
    j["sensor_replans"] = m.sensor_replans;
  }
  return j;
}

}  // namespace ugv
