#pragma once
// The JSON of a mission run's metrics: the object `ugv simulate --json` prints
// (keys as documented in docs/simulation.md), shared by every front end (the
// command line, the Python module) so that they report one format.

#include <nlohmann/json.hpp>

#include "ugv/sim/sim_types.h"

namespace ugv {

/// The metrics of one run: success, times, path, cross-track, clearance (null
/// without obstacles), saturation, effort, termination, steps, stop reason.
nlohmann::json MetricsJson(const SimMetrics& m);
/// {"cause": StopCauseName, "text": StopReasonText} for a stuck end, else null.
nlohmann::json StopReasonJson(const SimMetrics& m);

}  // namespace ugv
