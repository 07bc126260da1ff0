#pragma once
// Mission sets (docs/simulation.md, "Mission sets"): named families of
// missions beyond the thesis's three, run by simulate, compare and montecarlo
// mission by mission with a total.
//
// A spec is one of
//   NAME                   a built-in mission (BuiltinMissionNames()) -> one mission
//   FILE.yaml              a mission file -> one mission
//   SET[:ARG[:ARG...]]     a registered set (MissionSets()), e.g.
//                          any-heading                 16 obstacle-free missions
//                          random-obstacles:COUNT:SEED COUNT seeded obstacle fields
//   SPEC,SPEC,...          the missions of each in turn
// An existing file wins over a set of the same name.

#include <functional>
#include <string>
#include <vector>

#include "ugv/sim/mission.h"

namespace ugv {

/// One registered set.
struct MissionSetEntry {
  std::string name;     ///< the spec's head, e.g. "random-obstacles"
  std::string syntax;   ///< e.g. "random-obstacles[:COUNT[:SEED]]"
  std::string summary;  ///< one line for help texts
  /// The missions for the arguments after the name (split at ':'); throws
  /// InputError for bad arguments.
  std::function<std::vector<Mission>(const std::vector<std::string>& args)> make;
};

/// The registered sets, in the order help texts list them.
std::vector<MissionSetEntry> MissionSets();
/// True when `spec` names a registered set (whatever its arguments).
bool IsMissionSet(const std::string& spec);
/// The missions of a spec (see the header comment): one for a built-in name or a
/// file, several for a set. Throws InputError naming the spec for anything else.
std::vector<Mission> ResolveMissionSet(const std::string& spec);

/// The "any-heading" set: start (0, 0, psi0) with psi0 in {0, pi/2, pi, -pi/2} x
/// goals (1.6, 0.9), (-0.85, 0.85), (-0.85, -1.8), (0.95, -1.15): one per quadrant,
/// 1.84, 1.20, 1.99 and 1.49 m away at bearings 29, 135, -115 and -50 deg, chosen so
/// that the 16 missions have 16 different bearings of the goal relative to the start
/// heading (every 15-25 deg around the circle, up to 155 deg behind); no
/// obstacles, 60 s each.
std::vector<Mission> AnyHeadingMissions();

}  // namespace ugv
