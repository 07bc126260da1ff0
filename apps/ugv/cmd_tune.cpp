// ugv tune: joint tuning of a controller's settings and the APF gains by CMA-ES over a
// Monte-Carlo cost (sim/tuning.h, docs/tuning.md); runs under mpirun too.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "command.h"
#include "interrupt.h"
#include "mpi_campaign.h"
#include "sim_options.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/yaml_io.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/recording.h"
#include "ugv/sim/tuning.h"

namespace ugv::cli {
namespace {

struct Options {
  MissionFlags sim;
  std::string bounds = std::string(UGV_SOURCE_DIR) + "/config/tune.yaml";
  std::string held_out = "obstacle-free,real";
  std::string uncertainty;
  std::string out;
  int runs = 16;
  int held_out_runs = 0;
  int generations = 20;
  int population = 12;
  double sigma0 = 0.2;
  int threads = 0;
  bool json = false;
};

// The start point: the controller's defaults (with the first mission's settings for it) and
// the first mission's APF values, then --settings over them.
GncSettings StartSettings(const std::string& controller, const Mission& first,
                          const std::optional<GncSettings>& file) {
  GncSettings s;
  s.controller = controller;
  const auto it = first.controller_settings.find(controller);
  s.controller_settings =
      MakeController(controller, it != first.controller_settings.end() ? it->second
                                                                       : ControllerSettings{},
                     first.sample_time_s)
          ->Settings();
  s.apf = ApfSettings(first.apf);
  if (file) {
    for (const auto& [k, v] : file->controller_settings) s.controller_settings[k] = v;
    for (const auto& [k, v] : file->apf) s.apf[k] = v;
  }
  return s;
}

// --plant: one plant as for simulate, or a comma-separated list judged together.
std::vector<PlantSpec> PlantsFromFlags(const MissionFlags& flags) {
  if (flags.plant.empty()) return {PlantFromFlags(flags)};
  std::vector<PlantSpec> plants;
  for (const std::string& name : SplitList(flags.plant)) {
    MissionFlags one = flags;
    one.plant = name;
    plants.push_back(PlantFromFlags(one));
  }
  if (plants.empty()) throw InputError(fmt::format("--plant '{}': no plant named", flags.plant));
  return plants;
}

std::string PlantNames(const std::vector<PlantSpec>& plants) {
  std::string names;
  for (const PlantSpec& p : plants) names += (names.empty() ? "" : ", ") + (p.IsTwin() ? "twin" : p.source);
  return names;
}

std::string Settings(const ControllerSettings& s, const std::vector<TuneParameter>& tuned, bool apf) {
  std::string out;
  for (const TuneParameter& p : tuned)
    if (p.apf == apf)
      out += fmt::format("{}{} = {:.4g}", out.empty() ? "" : ", ", p.name, s.at(p.name));
  return out;
}

// What the settings file holds: the tuned parameters and those the start file gave
// (the rest are the controller's and the mission's own values wherever the file is used).
GncSettings Written(const GncSettings& best, const TuneSpace& space,
                    const std::optional<GncSettings>& file) {
  GncSettings out;
  out.controller = best.controller;
  auto keep = [&](bool apf, const std::string& key) {
    (apf ? out.apf : out.controller_settings)[key] =
        (apf ? best.apf : best.controller_settings).at(key);
  };
  for (const TuneParameter& p : space.parameters) keep(p.apf, p.name);
  if (file) {
    for (const auto& kv : file->controller_settings) keep(false, kv.first);
    for (const auto& kv : file->apf) keep(true, kv.first);
  }
  return out;
}

nlohmann::json CostJson(const CampaignCost& c) {
  return {{"cost", c.cost}, {"success_rate", c.success_rate}, {"runs", c.runs}};
}

const bool kRegistered = RegisterCommand({
    "tune",
    "Tune a controller's settings and the APF gains jointly (CMA-ES over a Monte-Carlo cost); "
    "writes a settings YAML",
    43,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      o->sim.mission = "obstacles";
      MissionOptionSpec spec;
      spec.mission_required = false;
      spec.seed_help = "Seed of the campaign's uncertainty draws and of the optimiser";
      spec.plant_help =
          "MODEL.json | twin (default as for simulate), or a comma-separated list: every candidate "
          "runs every mission on each plant with the same draws (robust to the plant model)";
      AddMissionOptions(app, o->sim, spec);
      app.get_option("--mission")
          ->description("Missions tuned on: comma-separated, each " + MissionHelp());
      app.get_option("--settings")
          ->description("Settings YAML to start from (default: the controller's defaults and "
                        "the first mission's APF values)");
      app.add_option("--bounds", o->bounds, "Tuned parameters, bounds and cost weights (YAML)")
          ->capture_default_str();
      app.add_option("--held-out", o->held_out,
                     "Missions the result is reported on, not tuned on (comma-separated)")
          ->capture_default_str();
      app.add_option("--runs", o->runs, "Monte-Carlo runs per mission and candidate")
          ->capture_default_str()
          ->check(CLI::Range(1, 1000000));
      app.add_option("--held-out-runs", o->held_out_runs,
                     "Runs per held-out mission (default: as --runs)")
          ->check(CLI::Range(1, 1000000));
      app.add_option("--generations", o->generations, "CMA-ES generations")
          ->capture_default_str()
          ->check(CLI::Range(1, 100000));
      app.add_option("--population", o->population, "Candidates per generation (>= 5)")
          ->capture_default_str()
          ->check(CLI::Range(5, 100000));
      app.add_option("--sigma0", o->sigma0,
                     "Initial CMA-ES step, as a fraction of each parameter's range")
          ->capture_default_str()
          ->check(CLI::Range(1e-6, 1.0));
      app.add_option("--uncertainty", o->uncertainty,
                     "Uncertainty YAML (default: the built-in ranges)");
      app.add_option("--threads", o->threads,
                     "Worker threads per process (default: all cores, shared by the processes "
                     "mpirun starts on a host)")
          ->check(CLI::Range(0, 1024));
      app.add_option("--out", o->out,
                     "Settings YAML to write (the best so far after every generation)")
          ->required();
      app.add_flag("--json", o->json, "Print the result as one JSON object");
      return [o]() {
        const MpiCampaign& mpi = MpiCampaign::Get();
        TuneCampaign campaign;
        campaign.missions = ResolveMissionSet(o->sim.mission);
        campaign.plants = PlantsFromFlags(o->sim);
        if (!o->uncertainty.empty()) campaign.uncertainty = LoadUncertainty(o->uncertainty);
        campaign.runs = o->runs;
        campaign.seed = o->sim.seed;
        TuneCampaign held_out = campaign;
        held_out.missions = ResolveMissionSet(o->held_out);
        held_out.runs = o->held_out_runs > 0 ? o->held_out_runs : o->runs;
        held_out.seed = MixSeed(o->sim.seed, 0x68656c64);  // other draws than the tuning's
        const std::string controller = ControllersFromFlags(o->sim).front();
        const std::optional<GncSettings> start_file = SettingsFromFlags(o->sim);
        const GncSettings start =
            StartSettings(controller, campaign.missions.front(), start_file);
        const TuneSpace space = LoadTuneSpace(o->bounds, start);

        InterruptScope interrupt;
        TuneExecution execution;
        execution.threads = o->threads > 0 ? o->threads : mpi.DefaultThreads();
        execution.share = mpi.share();
        execution.combine = [&mpi](std::vector<double>& v) { mpi.SumAll(v); };
        execution.stop = InterruptScope::flag();

        // The command that reproduces the run (the options as given; defaults left out).
        const std::string default_bounds = Options().bounds;
        const std::string made_by = fmt::format(
            "ugv tune --controller {} --mission {} --held-out {}{}{} --runs {} --held-out-runs {} "
            "--generations {} --population {} --sigma0 {} --seed {}{}{}",
            controller, o->sim.mission, o->held_out,
            o->sim.plant.empty() ? "" : " --plant " + o->sim.plant,
            o->bounds == default_bounds ? "" : " --bounds " + o->bounds, o->runs, held_out.runs,
            o->generations, o->population, FormatDouble(o->sigma0), o->sim.seed,
            o->uncertainty.empty() ? "" : " --uncertainty " + o->uncertainty,
            o->sim.settings.empty() ? "" : " --settings " + o->sim.settings);
        const auto started = std::chrono::steady_clock::now();
        TuneOptions options;
        options.generations = o->generations;
        options.population = o->population;
        options.sigma0 = o->sigma0;
        options.seed = o->sim.seed;
        double last_written = -1.0;
        std::unique_ptr<Tuner> tuner;
        options.progress = [&](const TuneGeneration& g) {
          if (!mpi.root()) return;
          const double elapsed =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
          std::fprintf(stderr,
                       "generation %d/%d: best J %.4f (this generation: best %.4f, mean %.4f), %d "
                       "candidates, %.1f s\n",
                       g.generation, o->generations, g.best_cost, g.generation_best,
                       g.generation_mean, g.evaluations, elapsed);
          if (g.best_cost != last_written && tuner != nullptr) {
            WriteFileAtomically(o->out, GncSettingsToYaml(Written(tuner->Result().best, space, start_file), made_by));
            last_written = g.best_cost;
          }
        };
        tuner = std::make_unique<Tuner>(space, campaign, options, execution);
        tuner->Initialise();
        int done = 0;
        while (done < o->generations && tuner->Step()) ++done;
        TuneResult r = tuner->Result();
        if (r.evaluations == 0)
          throw InputError("interrupted before the start point was evaluated: nothing written");
        if (done == o->generations) r.termination = fmt::format("{} generations done", done);
        // Interrupted: the best so far is written at once, without the held-out report.
        CampaignCost start_held, best_held;
        if (!r.interrupted) {
          start_held = EvaluateCampaign(start, held_out, space.weights, execution);
          best_held = EvaluateCampaign(r.best, held_out, space.weights, execution);
          r.interrupted = start_held.interrupted || best_held.interrupted;
        }
        const std::string held_out_text =
            r.interrupted
                ? std::string("not evaluated (interrupted)")
                : fmt::format("{:.4f} at the start, {:.4f} tuned ({} runs each); success {:.1f} % -> "
                              "{:.1f} %",
                              start_held.cost, best_held.cost,
                              held_out.runs, 100.0 * start_held.success_rate,
                              100.0 * best_held.success_rate);
        const std::string comment = fmt::format(
            "{}\nJ on the tuned-on missions: {} at the start, {} tuned ({} generations, {} "
            "candidates{})\nJ on the held-out missions: {}",
            made_by, FormatDouble(r.start_cost), FormatDouble(r.best_cost), r.generations,
            r.evaluations, r.interrupted ? ", interrupted" : "", held_out_text);
        if (!mpi.root()) return r.interrupted ? InterruptScope::exit_code() : 0;
        WriteFileAtomically(o->out, GncSettingsToYaml(Written(r.best, space, start_file), comment));
        if (o->json) {
          nlohmann::json j;
          j["controller"] = controller;
          j["missions"] = o->sim.mission;
          j["held_out"] = o->held_out;
          j["start_cost"] = r.start_cost;
          j["best_cost"] = r.best_cost;
          j["generations"] = r.generations;
          j["evaluations"] = r.evaluations;
          j["interrupted"] = r.interrupted;
          j["held_out_start"] = r.interrupted ? nlohmann::json(nullptr) : CostJson(start_held);
          j["held_out_best"] = r.interrupted ? nlohmann::json(nullptr) : CostJson(best_held);
          const GncSettings written = Written(r.best, space, start_file);
          j["controller_settings"] = written.controller_settings;
          j["apf"] = written.apf;
          j["processes"] = mpi.size();
          j["out"] = o->out;
          fmt::print("{}\n", j.dump());
        } else {
          fmt::print("tuned {} on {} ({}): {} generations, {} candidates x {} runs, {}\n",
                     controller, o->sim.mission,
                     PlantNames(campaign.plants), r.generations,
                     r.evaluations,
                     campaign.runs * static_cast<int>(campaign.missions.size() * campaign.plants.size()),
                     r.termination);
          fmt::print("  J tuned-on ({}): {:.4f} at the start -> {:.4f}\n", o->sim.mission,
                     r.start_cost, r.best_cost);
          fmt::print("  J held-out ({}): {}\n", o->held_out, held_out_text);
          fmt::print("  controller             {}\n",
                     Settings(r.best.controller_settings, space.parameters, false));
          fmt::print("  apf                    {}\n", Settings(r.best.apf, space.parameters, true));
          fmt::print("  wrote {}\n", o->out);
        }
        if (r.interrupted) {
          std::fflush(stdout);
          std::fprintf(stderr,
                       "ugv tune: interrupted: %s holds the best of the %d candidates evaluated\n",
                       o->out.c_str(), r.evaluations);
          return InterruptScope::exit_code();
        }
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
