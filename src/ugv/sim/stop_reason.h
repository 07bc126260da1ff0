#pragma once
// Why a mission ended `stuck` (docs/simulation.md, "Why a mission stopped").
//
// Over the time since the last progress towards the goal (the stuck detector's
// window), StopDiagnostics keeps what explains the lack of progress, step by
// step and without allocation; at the end Explain() names the first cause that holds:
//   dead-zone            both PWM commands inside the motors' dead band
//                        (|PWM_L| < band_L and |PWM_R| < band_R) for at least half
//                        the time since the last progress: the tracks barely move;
//   blocked-by-obstacle  the robot ends within an obstacle's APF influence distance
//                        and the total APF force is below half the attraction: the
//                        repulsion cancels it (a local minimum of the potential);
//   oscillating          the turn command (omega_c) reversed its sign at least
//                        kOscillationReversals times while the path grew by more than
//                        the detector's progress distance;
//   no-progress          anything else (e.g. circling), with the distance travelled;
//   no-path              (set by the executor, with a planner) the last plan found no
//                        route on the inflated grid.
// With a planner the text ends with the recoveries that ran (sim/mission_navigator.h).
// The dead band is the plant's (PWM units of the command, after the motors' gain):
// the simulator takes it from the twin configuration (TwinDeadZoneUs) or the
// mission setting stuck.dead_zone_us.

#include <string>

#include "ugv/control/controller.h"
#include "ugv/model/plant.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/sim_types.h"

namespace ugv {

inline constexpr int kOscillationReversals = 4;

/// One line, e.g. "commands inside the motors' dead zone (|PWM_L| < 3223 us, |PWM_R| <
/// 3804 us) for 6.0 s: the tracks do not break away".
std::string StopReasonText(const StopReason& r);

class StopDiagnostics {
 public:
  /// Forgets everything (start of a mission, or progress at time t_s).
  void Restart(double t_s);
  /// One commanded step; `path_step_m` is the true path since the previous one.
  void Observe(double path_step_m, const ControllerOutput& c, PwmCommand band_us);
  /// The explanation at the end (t_s) of a stuck mission with the robot at `nav`.
  StopReason Explain(const Mission& m, double t_s, const Pose2& nav, PwmCommand band_us) const;
  /// The same for an APF that attracted to `apf_goal` (a planner's carrot).
  StopReason Explain(const Mission& m, double t_s, const Pose2& nav, PwmCommand band_us,
                     Vec2 apf_goal) const;

 private:
  double since_s_ = 0.0;
  int inside_steps_ = 0;  ///< steps with both commands inside the dead band
  double travelled_m_ = 0.0;
  int reversals_ = 0;
  double last_turn_sign_ = 0.0;
  ControlMode mode_ = ControlMode::kTrack;
};

}  // namespace ugv
