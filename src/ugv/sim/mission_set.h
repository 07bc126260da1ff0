#pragma once
// Mission sets (docs/simulation.md): what a tuning or evaluation campaign runs over.

#include <string>
#include <vector>

#include "ugv/sim/mission.h"

namespace ugv {

/// The missions of `spec`: a built-in mission name or FILE.yaml (one mission), or a
/// comma-separated list of those. Throws InputError for an empty spec or an unknown name.
std::vector<Mission> ResolveMissionSet(const std::string& spec);

}  // namespace ugv
