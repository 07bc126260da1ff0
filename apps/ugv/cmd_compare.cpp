// ugv compare: several controllers on one mission (or each mission of a set), side by
// side (thesis figs 4.10, 4.17).

#include <fmt/format.h>

#include <map>
#include <memory>

#include "command.h"
#include "output_paths.h"
#include "sim_options.h"
#include "sim_report.h"
#include "ugv/core/files.h"
#include "ugv/sim/stop_reason.h"

namespace ugv::cli {
namespace {

struct Options {
  MissionFlags sim = [] {
    MissionFlags f;
    f.controller = "smc,pid";
    return f;
  }();
  std::string out;
  bool json = false;
  bool strict = false;
};

void PrintTable(const Mission& mission, const std::vector<SimResult>& runs) {
  fmt::print("mission {} / plant {}\n", mission.name, runs.front().plant_description);
  fmt::print("{:<12} {:>8} {:>10} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8}\n", "controller", "result",
             "time_s", "path_m", "max_ct_m", "rms_ct_m", "clear_m", "sat", "TV");
  for (const SimResult& r : runs) {
    const SimMetrics& m = r.metrics;
    fmt::print("{:<12} {:>8} {:>10.1f} {:>8.3f} {:>9.4f} {:>9.4f} {:>9} {:>8.3f} {:>8.3f}\n",
               r.controller, TerminationName(m.termination), m.time_s, m.path_length_m,
               m.max_abs_cross_track_m, m.rms_cross_track_m,
               std::isfinite(m.min_clearance_m) ? fmt::format("{:.3f}", m.min_clearance_m)
                                                : std::string("-"),
               m.saturation_fraction, m.command_total_variation);
  }
  for (const SimResult& r : runs)
    if (r.metrics.termination == Termination::kStuck)
      fmt::print("{} stopped because {}\n", r.controller, StopReasonText(r.metrics.stop));
}

const bool kRegistered = RegisterCommand({
    "compare",
    "Run several controllers on one mission (or each mission of a set): a side-by-side table "
    "and overlaid trajectories",
    41,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      MissionOptionSpec spec;
      spec.controller_list = true;
      spec.mission_sets = true;
      spec.navigation = true;
      AddMissionOptions(app, o->sim, spec);
      app.add_option("--out", o->out,
                     "Directory for the time series and the comparison plot (for a set: one "
                     "subdirectory per mission)");
      app.add_flag("--json", o->json,
                   "Print {\"controllers\": {name: metrics}} as one JSON object (for a set: "
                   "{\"missions\": [...], \"total\": {name: ...}})");
      app.add_flag(
          "--strict", o->strict,
          "Exit 3 when a controller does not reach the goal (default: 0, the table says it)");
      return [o]() {
        // Unknown names fail before any run; --settings is read once.
        const SimSetup setup = SetupFromFlags("compare", o->sim);
        CommandPaths()
            .Missions(o->sim)
            .Output("--out", o->out, OutputKind::kDirectoryOfFiles)
            .CheckAndMakeDirectories();
        const std::vector<Mission>& missions = setup.missions;
        const bool set = setup.mission_set;
        const std::vector<std::string>& names = setup.controllers;
        SimOptions options = setup.options;
        std::vector<SimResult> all;
        std::map<std::string, std::vector<SimMetrics>> by_controller;
        nlohmann::json per_mission = nlohmann::json::array();
        for (const Mission& mission : missions) {
          std::vector<SimResult> runs;
          for (const auto& n : names) {
            options.controller = n;
            runs.push_back(RunMission(mission, options));
            by_controller[n].push_back(runs.back().metrics);
          }
          std::vector<std::string> files;
          if (!o->out.empty()) {
            const std::string dir = set ? o->out + "/" + SafeFileStem(mission.name) : o->out;
            files = WriteComparisonPlot(dir, mission, runs);
            for (const SimResult& r : runs) {
              const auto more = WriteRunOutputs(dir, mission, r, mission.name + "_" + r.controller);
              files.insert(files.end(), more.begin(), more.end());
            }
          }
          nlohmann::json j;
          j["mission"] = mission.name;
          for (const SimResult& r : runs) j["controllers"][r.controller] = MetricsJson(r.metrics);
          if (o->json) {
            if (set) {
              per_mission.push_back(j);
            } else {
              j["plant"] = runs.front().plant_description;
              j["seed"] = o->sim.seed;
              fmt::print("{}\n", j.dump());
            }
          } else {
            PrintTable(mission, runs);
            for (const auto& f : files) fmt::print("wrote {}\n", f);
          }
          for (SimResult& r : runs) r.ReleaseTrace();  // reported and written: keep the metrics
          all.insert(all.end(), runs.begin(), runs.end());
        }
        if (set) {
          if (o->json) {
            nlohmann::json j;
            j["mission_set"] = o->sim.mission;
            j["plant"] = all.front().plant_description;
            j["seed"] = o->sim.seed;
            j["missions"] = per_mission;
            for (const auto& n : names) j["total"][n] = SetTotalJson(by_controller[n]);
            fmt::print("{}\n", j.dump());
          } else {
            for (const auto& n : names)
              PrintSetTotal(o->sim.mission + " / " + n + " / " + all.front().plant_description,
                            by_controller[n]);
          }
        }
        return MissionExitStatus("compare", all, o->strict);
      };
    },
});

}  // namespace
}  // namespace ugv::cli
