#pragma once
// Shared by the simulate / compare / montecarlo / sitl commands: exit
// statuses, JSON reports and gnuplot plots of simulation results (their
// options: sim_options.h).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ugv/core/output_files.h"  // EnsureOutputDirectory for every --out directory
#include "ugv/sim/sim_json.h"       // MetricsJson: the `ugv simulate --json` object
#include "ugv/sim/simulator.h"

namespace ugv::cli {

/// The exit status of `simulate` / `compare` after their report (docs/cli.md):
/// a plant fault is an error (1, the model is broken) with one stderr line; a
/// run that did not reach its goal is kExitMissionFailed with --strict, else 0.
int MissionExitStatus(const std::string& command, const std::vector<SimResult>& runs, bool strict);

/// Reports over a mission set: a header, one row per mission (result, time, final
/// distance, why it stopped), a total line; and the total as JSON ({"missions",
/// "successes", "success_rate", "terminations": {...}, "stuck_causes": {...}}).
void PrintSetHeader();
void PrintSetRow(const std::string& mission, const SimMetrics& m);
void PrintSetTotal(const std::string& label, const std::vector<SimMetrics>& runs);
nlohmann::json SetTotalJson(const std::vector<SimMetrics>& runs);
/// Termination counts as JSON {"goal", "collision", "timeout", "stuck", "plant_fault"}.
nlohmann::json TerminationsJson(const std::vector<SimMetrics>& runs);
/// Stuck ends by cause as JSON {"dead-zone": n, ...} (every cause, zeros included).
nlohmann::json StuckCausesJson(const std::vector<SimMetrics>& runs);
/// "dead-zone 3, oscillating 1" (causes with at least one stuck end), "" without any.
std::string StuckCausesText(const std::vector<SimMetrics>& runs);

/// Writes DIR/<stem>.csv, the gnuplot scripts and PNGs of one run (thesis figs 4.4-4.9),
/// and DIR/<stem>_mission.yaml, the mission they belong to. `stem` is sanitised
/// (SafeFileStem); DIR holding the outputs of a different mission under that stem
/// is an InputError (rerunning the same mission replaces them).
/// Returns the files written. Plots need gnuplot on PATH; without it a warning
/// is printed and only the data and scripts are written.
std::vector<std::string> WriteRunOutputs(const std::string& dir, const Mission& mission,
                                         const SimResult& r, const std::string& stem);

/// Writes the overlaid trajectories of several runs (thesis figs 4.10, 4.17).
std::vector<std::string> WriteComparisonPlot(const std::string& dir, const Mission& mission,
                                             const std::vector<SimResult>& runs);

/// Writes SCRIPT into DIR and runs gnuplot on it there; false (with a warning) when it cannot.
bool RunGnuplot(const std::string& dir, const std::string& script_name, const std::string& script);
/// The common head of the plot scripts: PNG terminal, CSV with column headers, grid.
std::string PlotHeader();
/// Writes DIR/<stem>_obstacles.csv and returns the gnuplot plot terms drawing the obstacles
/// (at the collision radius and the APF influence), the goal tolerance and the start.
std::string WriteScene(const std::string& dir, const Mission& mission, const std::string& stem);
}  // namespace ugv::cli
