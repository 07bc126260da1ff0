// ugv simulate: one closed-loop mission (plant + odometry + APF + controller), or
// every mission of a set with a total.

#include <fmt/format.h>

#include <memory>

#include "command.h"
#include "output_paths.h"
#include "sim_options.h"
#include "sim_report.h"
#include "ugv/sim/stop_reason.h"

namespace ugv::cli {
namespace {

struct Options {
  MissionFlags sim;
  std::string out;
  bool json = false;
  bool strict = false;
};

void PrintRun(const Mission& mission, const SimResult& r, const std::vector<std::string>& files) {
  const SimMetrics& m = r.metrics;
  fmt::print("mission {} / controller {} / plant {}\n", mission.name, r.controller,
             r.plant_description);
  fmt::print("  termination            {}{}\n", TerminationName(m.termination),
             m.success ? " (success)" : "");
  if (m.termination == Termination::kStuck)
    fmt::print("  stopped because        {}\n", StopReasonText(m.stop));
  if (m.termination == Termination::kPlantFault)
    fmt::print(
        "  the plant returned a non-finite wheel speed (an identified model whose free "
        "run diverged); the mission stopped there\n");
  fmt::print("  time                   {:.1f} s\n", m.time_s);
  fmt::print("  path length            {:.3f} m\n", m.path_length_m);
  fmt::print("  cross-track max / rms  {:.4f} / {:.4f} m\n", m.max_abs_cross_track_m,
             m.rms_cross_track_m);
  if (std::isfinite(m.min_clearance_m))
    fmt::print("  min clearance          {:.3f} m\n", m.min_clearance_m);
  fmt::print("  final distance         {:.3f} m\n", m.final_distance_m);
  fmt::print("  saturation fraction    {:.3f}\n", m.saturation_fraction);
  fmt::print("  command total variation {:.3f}\n", m.command_total_variation);
  for (const auto& f : files) fmt::print("  wrote {}\n", f);
}

const bool kRegistered = RegisterCommand({
    "simulate",
    "Simulate a mission (or each mission of a set) in closed loop (APF guidance, odometry, "
    "control by " +
        ControllerHelp() + ") on a plant model",
    40,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      MissionOptionSpec spec;
      spec.mission_sets = true;
      spec.navigation = true;
      spec.plant_help =
          "MODEL.json | twin (default: data/models/devastator_narx_thesis.json when available, "
          "else twin)";
      AddMissionOptions(app, o->sim, spec);
      app.add_option("--out", o->out, "Directory for the time series (CSV) and plots (PNG)");
      app.add_flag("--json", o->json, "Print the metrics as one JSON object");
      app.add_flag(
          "--strict", o->strict,
          "Exit 3 when the mission does not reach its goal (default: 0, the metrics say it)");
      return [o]() {
        const SimSetup setup = SetupFromFlags("simulate", o->sim);
        CommandPaths()
            .Missions(o->sim)
            .Output("--out", o->out, OutputKind::kDirectoryOfFiles)
            .CheckAndMakeDirectories();
        const std::vector<Mission>& missions = setup.missions;
        const SimOptions& options = setup.options;
        const bool set = setup.mission_set;
        std::vector<SimResult> runs;
        nlohmann::json per_mission = nlohmann::json::array();
        if (set && !o->json) PrintSetHeader();
        for (const Mission& mission : missions) {
          runs.push_back(RunMission(mission, options));
          const SimResult& r = runs.back();
          std::vector<std::string> files;
          if (!o->out.empty())
            files = WriteRunOutputs(o->out, mission, r, mission.name + "_" + r.controller);
          nlohmann::json j = MetricsJson(r.metrics);
          j["mission"] = mission.name;
          if (!set) {
            j["controller"] = r.controller;
            j["plant"] = r.plant_description;
            j["seed"] = o->sim.seed;
            if (o->json)
              fmt::print("{}\n", j.dump());
            else
              PrintRun(mission, r, files);
          } else if (o->json) {
            per_mission.push_back(j);
          } else {
            PrintSetRow(mission.name, r.metrics);
            for (const auto& f : files) fmt::print("  wrote {}\n", f);
          }
          runs.back().ReleaseTrace();  // reported and written: a set keeps only the metrics
        }
        if (set) {
          std::vector<SimMetrics> metrics;
          for (const SimResult& r : runs) metrics.push_back(r.metrics);
          if (o->json) {
            nlohmann::json j;
            j["mission_set"] = o->sim.mission;
            j["controller"] = runs.front().controller;
            j["plant"] = runs.front().plant_description;
            j["seed"] = o->sim.seed;
            j["missions"] = per_mission;
            j["total"] = SetTotalJson(metrics);
            fmt::print("{}\n", j.dump());
          } else {
            PrintSetTotal(o->sim.mission + " / " + runs.front().controller + " / " +
                              runs.front().plant_description,
                          metrics);
          }
        }
        return MissionExitStatus("simulate", runs, o->strict);
      };
    },
});

}  // namespace
}  // namespace ugv::cli
