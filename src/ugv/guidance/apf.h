#pragma once
// Artificial potential field guidance (thesis §3.2.1, docs/simulation.md).
//
// Symbols: q robot position, q_g goal, rho_f = ||q - q_g||, rho = distance from
// q to an obstacle's surface (centre distance minus the obstacle radius).
//
//   attractive (quadratic inside d, conic beyond):
//     U_att = 1/2 K rho_f^2                 F_att = -K (q - q_g)               rho_f <= d
//     U_att = d K rho_f - 1/2 K d^2         F_att = -d K (q - q_g) / rho_f     rho_f >  d
//   repulsive, per obstacle (zero beyond the influence distance rho0):
//     U_rep = 1/2 eta (1/rho - 1/rho0)^2    F_rep = eta (1/rho - 1/rho0) (1/rho^2) grad(rho)
//     grad(rho) = (q - q_obs) / ||q - q_obs||                              rho <= rho0
//   (the thesis writes rho_f^2 <= d and rho_f^2 <= rho0: typos, docs/simulation.md)
//   F = F_att + sum F_rep
//   references:  psi_d = atan2(F_y, F_x)
//                V_d   = V_max theta^h / (theta^h + Delta^h),  Delta = |wrap(psi_d - psi)|
//   so the robot slows down to turn (Delta is left undefined by the thesis; this is the project's
//   choice).
//
// Known weakness of the method: local minima (F = 0 away from the goal). The
// StuckDetector below reports a lack of progress; the optional escape turns
// the repulsive forces by +90 degrees for a while (a vortex field), which
// walks the robot around the obstacle that traps it.
//
// Everything here is allocation-free and a pure function of its arguments,
// except StuckDetector, whose state is an explicit value type.

#include <span>

#include "ugv/core/parameter_table.h"
#include "ugv/core/pose.h"

namespace ugv {

/// A point obstacle, optionally with a radius (distances are then measured to its surface).
struct Obstacle {
  Vec2 position_m;
  double radius_m = 0.0;  ///< >= 0
};

/// APF parameters. Defaults make the three thesis missions succeed on the
/// identified plant and on the twin (see docs/simulation.md for the choice). Names,
/// units, defaults, ranges and default tuning bounds are those of the parameter
/// table (ApfParameterTable, apf.cpp; `ugv tune --help` prints it).
struct ApfParams {
  ApfParams();       ///< the table's defaults
  double k_att;      ///< K, attractive gain [1/s when F is read as a velocity]
  double d_m;        ///< d, quadratic-to-conic switch distance [m]
  double eta;        ///< eta, repulsive gain [m^3/s]
  double rho0_m;     ///< rho0, obstacle influence distance [m]
  double v_max_m_s;  ///< V_max, speed reference with no heading error [m/s]
  double theta_rad;  ///< theta, heading error at which V_d = V_max / 2 [rad]
  double h;          ///< h, sharpness of the speed roll-off
  /// Surface distance below which rho is clamped (the field is singular on the surface) [m].
  double min_distance_m;
};

/// The APF's parameter table ("apf"): what a mission's and a settings file's `apf`
/// mappings accept, and the APF part of `ugv tune`'s search space.
const BoundParameterTable<ApfParams>& ApfParameterTable();

/// Throws InputError "<where>: <name> = <value> is out of range (...)" for the first
/// parameter out of its range (ApfParameterTable).
void ValidateApfParams(const ApfParams& p, const char* where);

struct ApfReference {
  double v_ref_m_s = 0.0;    ///< V_d
  double psi_ref_rad = 0.0;  ///< psi_d, wrapped
  Vec2 force;                ///< F = F_att + sum F_rep
  Vec2 force_att;            ///< F_att alone
};

/// F_att at q.
Vec2 AttractiveForce(const ApfParams& p, Vec2 q, Vec2 goal);
/// F_rep of one obstacle at q; zero beyond rho0. `vortex` turns it by +90 degrees (escape mode).
Vec2 RepulsiveForce(const ApfParams& p, Vec2 q, const Obstacle& obs, bool vortex = false);
/// U = U_att + sum U_rep at q (for checks and plots; F = -grad U where rho > min_distance).
double Potential(const ApfParams& p, Vec2 q, Vec2 goal, std::span<const Obstacle> obstacles);
/// Total force and the (psi_d, V_d) references for a robot at `pose`.
ApfReference ComputeApf(const ApfParams& p, const Pose2& pose, Vec2 goal,
                        std::span<const Obstacle> obstacles, bool vortex = false);

/// Tracking reference for the SMC (thesis §4.2): x_d = x_r + Ts V_d cos(psi_d), y_d likewise.
inline Vec2 TrackingPoint(const Pose2& pose, double v_ref_m_s, double psi_ref_rad, double ts_s) {
  return {pose.x_m + ts_s * v_ref_m_s * std::cos(psi_ref_rad),
          pose.y_m + ts_s * v_ref_m_s * std::sin(psi_ref_rad)};
}

// ---------------------------------------------------------------------------
// Stuck / local-minimum detection and escape.

struct StuckParams {
  /// Stuck when the distance to the goal has not shrunk by progress_m within window_s.
  double window_s = 6.0;           ///< > 0
  double progress_m = 0.05;        ///< > 0
  bool escape = false;             ///< on detection, run the vortex escape instead of giving up
  double escape_duration_s = 6.0;  ///< how long the repulsive field stays turned [s], > 0
  int max_escapes = 3;             ///< further detections after this many escapes end the mission
  /// The motors' PWM dead band used to explain a stuck end [us]; < 0 (default): the
  /// plant's own (docs/simulation.md, "Why a mission stopped").
  double dead_zone_us = -1.0;
};

void ValidateStuckParams(const StuckParams& p, const char* where);

struct StuckState {
  double best_distance_m = 0.0;
  double best_time_s = 0.0;
  double escape_until_s = -1.0;
  int escapes = 0;
  bool initialized = false;
};

enum class StuckVerdict { kProgressing, kEscaping, kStuck };

/// One detector step at time t with the current distance to the goal; returns
/// the verdict and the next state. kEscaping means: use the vortex field now.
StuckVerdict StuckStep(const StuckParams& p, const StuckState& s, double time_s,
                       double distance_to_goal_m, StuckState* next);

}  // namespace ugv
