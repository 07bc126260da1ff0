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
#include "output_paths.h"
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
  std::string bounds;  ///< empty: the parameter tables' tuning bounds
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

// The start point: the controller's defaults with the first mission's settings for it,
// the first mission's APF values, then --settings over both (resolved once).
GncConfig StartConfig(const std::string& controller, const Mission& first,
                      const std::optional<GncSettings>& file, const std::string& path) {
  return ResolveGnc(file ? ApplyGncSettings(first, *file, "--settings " + path) : first,
                    controller);
}

// --plant: one plant as for simulate, or a comma-separated list judged together.
std::vector<PlantSpec> PlantsFromFlags(const MissionFlags& flags) {
  if (flags.plant.empty()) return {PlantFromFlags(flags)};
  std::vector<PlantSpec> plants;
  for (const std::string& name : SplitNameList(flags.plant, "--plant")) {
    MissionFlags one = flags;
    one.plant = name;
    plants.push_back(PlantFromFlags(one));
  }
  if (plants.empty()) throw InputError(fmt::format("--plant '{}': no plant named", flags.plant));
  return plants;
}

std::string PlantNames(const std::vector<PlantSpec>& plants) {
  std::string names;
  for (const PlantSpec& p : plants)
    names += (names.empty() ? "" : ", ") + (p.IsTwin() ? "twin" : p.source);
  return names;
}

std::string Settings(const ControllerSettings& s, const std::vector<TuneParameter>& tuned,
                     bool apf) {
  std::string out;
  for (const TuneParameter& p : tuned)
    if (p.apf == apf)
      out += fmt::format("{}{} = {:.4g}", out.empty() ? "" : ", ", p.name, s.at(p.name));
  return out;
}

// What the settings file holds: the tuned parameters and those the start file gave
// (the rest are the controller's and the mission's own values wherever the file is used).
GncSettings Written(const GncConfig& best, const TuneSpace& space,
                    const std::optional<GncSettings>& file) {
  const ControllerSettings controller = best.controller.parameters.ToMap();
  const ControllerSettings apf = ApfSettings(best.apf);
  GncSettings out;
  out.controller = best.controller.controller;
  auto keep = [&](bool is_apf, const std::string& key) {
    (is_apf ? out.apf : out.controller_settings)[key] = (is_apf ? apf : controller).at(key);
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

// What one run of the command works on, resolved from the options once.
struct TuneSetup {
  TuneCampaign campaign, held_out;
  std::string controller;
  std::optional<GncSettings> start_file;  ///< --settings, read once
  TuneSpace space;
  TuneExecution execution;
  std::string made_by;  ///< the command that reproduces the run (defaults left out)
};

std::string MadeBy(const Options& o, const std::string& controller, int held_out_runs) {
  return fmt::format(
      "ugv tune --controller {} --mission {} --held-out {}{}{} --runs {} --held-out-runs {} "
      "--generations {} --population {} --sigma0 {} --seed {}{}{}{}{}{}",
      controller, o.sim.mission, o.held_out, o.sim.plant.empty() ? "" : " --plant " + o.sim.plant,
      o.bounds.empty() ? "" : " --bounds " + o.bounds, o.runs, held_out_runs, o.generations,
      o.population, FormatDouble(o.sigma0), o.sim.seed,
      o.uncertainty.empty() ? "" : " --uncertainty " + o.uncertainty,
      o.sim.settings.empty() ? "" : " --settings " + o.sim.settings,
      o.sim.planner.empty() ? "" : " --planner " + o.sim.planner,
      o.sim.estimate.empty() ? "" : " --estimate " + o.sim.estimate,
      o.sim.map.empty() ? "" : " --map " + o.sim.map);
}

TuneSetup Setup(const Options& o) {
  const MpiCampaign& mpi = MpiCampaign::Get();
  TuneSetup t;
  t.campaign.missions = ResolveMissionSet(o.sim.mission);
  NavigationFromFlags(o.sim, t.campaign.missions);
  t.campaign.plants = PlantsFromFlags(o.sim);
  if (!o.uncertainty.empty()) t.campaign.uncertainty = LoadUncertainty(o.uncertainty);
  t.campaign.runs = o.runs;
  t.campaign.seed = o.sim.seed;
  t.held_out = t.campaign;
  t.held_out.missions = ResolveMissionSet(o.held_out);
  NavigationFromFlags(o.sim, t.held_out.missions);
  t.held_out.runs = o.held_out_runs > 0 ? o.held_out_runs : o.runs;
  t.held_out.seed = MixSeed(o.sim.seed, 0x68656c64);  // other draws than the tuning's
  t.start_file = SettingsFromFlags(o.sim);
  t.controller = ControllersFromFlags(o.sim, t.start_file).front();
  const GncConfig start =
      StartConfig(t.controller, t.campaign.missions.front(), t.start_file, o.sim.settings);
  t.space = o.bounds.empty() ? DefaultTuneSpace(start) : LoadTuneSpace(o.bounds, start);
  t.execution.threads = o.threads > 0 ? o.threads : mpi.DefaultThreads();
  t.execution.share = mpi.share();
  t.execution.combine = [&mpi](std::vector<double>& v) { mpi.SumAll(v); };
  t.execution.stop = InterruptScope::flag();
  t.made_by = MadeBy(o, t.controller, t.held_out.runs);
  return t;
}

// CMA-ES until --generations or its end; the best so far is written after every
// generation that improved it: to --out when it is a new file, else beside it.
TuneResult Search(const Options& o, const TuneSetup& t, OutputTarget& target) {
  const MpiCampaign& mpi = MpiCampaign::Get();
  const auto started = std::chrono::steady_clock::now();
  TuneOptions options;
  options.generations = o.generations;
  options.population = o.population;
  options.sigma0 = o.sigma0;
  options.seed = o.sim.seed;
  double last_written = -1.0;
  std::unique_ptr<Tuner> tuner;
  options.progress = [&](const TuneGeneration& g) {
    if (!mpi.root()) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::fprintf(stderr,
                 "generation %d/%d: best J %.4f (this generation: best %.4f, mean %.4f), %d "
                 "candidates, %.1f s\n",
                 g.generation, o.generations, g.best_cost, g.generation_best, g.generation_mean,
                 g.evaluations, elapsed);
    if (g.best_cost != last_written && tuner != nullptr) {
      WriteFileAtomically(
          target.Partial(),
          GncSettingsToYaml(Written(tuner->Result().best, t.space, t.start_file), t.made_by));
      last_written = g.best_cost;
    }
  };
  tuner = std::make_unique<Tuner>(t.space, t.campaign, options, t.execution);
  tuner->Initialise();
  int done = 0;
  while (done < o.generations && tuner->Step()) ++done;
  TuneResult r = tuner->Result();
  if (r.evaluations == 0)
    throw InputError("interrupted before the start point was evaluated: nothing written");
  if (done == o.generations) r.termination = fmt::format("{} generations done", done);
  return r;
}

void PrintJson(const Options& o, const TuneSetup& t, const TuneResult& r,
               const CampaignCost& start_held, const CampaignCost& best_held,
               const std::string& out_path) {
  nlohmann::json j;
  j["controller"] = t.controller;
  j["missions"] = o.sim.mission;
  j["held_out"] = o.held_out;
  j["start_cost"] = r.start_cost;
  j["best_cost"] = r.best_cost;
  j["generations"] = r.generations;
  j["evaluations"] = r.evaluations;
  j["interrupted"] = r.interrupted;
  j["held_out_start"] = r.interrupted ? nlohmann::json(nullptr) : CostJson(start_held);
  j["held_out_best"] = r.interrupted ? nlohmann::json(nullptr) : CostJson(best_held);
  const GncSettings written = Written(r.best, t.space, t.start_file);
  j["controller_settings"] = written.controller_settings;
  j["apf"] = written.apf;
  j["processes"] = MpiCampaign::Get().size();
  j["out"] = out_path;
  fmt::print("{}\n", j.dump());
}

void PrintText(const Options& o, const TuneSetup& t, const TuneResult& r,
               const std::string& held_out_text, const std::string& written) {
  const TuneCampaign& c = t.campaign;
  fmt::print("tuned {} on {} ({}): {} generations, {} candidates x {} runs, {}\n", t.controller,
             o.sim.mission, PlantNames(c.plants), r.generations, r.evaluations,
             c.runs * static_cast<int>(c.missions.size() * c.plants.size()), r.termination);
  fmt::print("  J tuned-on ({}): {:.4f} at the start -> {:.4f}\n", o.sim.mission, r.start_cost,
             r.best_cost);
  fmt::print("  J held-out ({}): {}\n", o.held_out, held_out_text);
  fmt::print("  controller             {}\n",
             Settings(r.best.controller.parameters.ToMap(), t.space.parameters, false));
  fmt::print("  apf                    {}\n",
             Settings(ApfSettings(r.best.apf), t.space.parameters, true));
  fmt::print("  wrote {}\n", written);
}

// Refuses an --out that is one of the inputs, before any work.
void CheckPaths(const Options& o) {
  CommandPaths()
      .Inputs("--mission", o.sim.mission)
      .Inputs("--held-out", o.held_out)
      .Inputs("--plant", o.sim.plant)
      .Input("--settings", o.sim.settings)
      .Input("--bounds", o.bounds)
      .Input("--uncertainty", o.uncertainty)
      .Output("--out", o.out)
      .Check();
}

int RunTune(const Options& o) {
  const MpiCampaign& mpi = MpiCampaign::Get();
  InterruptScope interrupt;
  CheckPaths(o);
  OutputTarget target(o.out);
  const TuneSetup t = Setup(o);
  TuneResult r = Search(o, t, target);
  // Interrupted: the best so far is written at once, without the held-out report.
  CampaignCost start_held, best_held;
  if (!r.interrupted) {
    start_held = EvaluateCampaign(t.space.start, t.held_out, t.space.weights, t.execution);
    best_held = EvaluateCampaign(r.best, t.held_out, t.space.weights, t.execution);
    r.interrupted = start_held.interrupted || best_held.interrupted;
  }
  const std::string held_out_text =
      r.interrupted ? std::string("not evaluated (interrupted)")
                    : fmt::format(
                          "{:.4f} at the start, {:.4f} tuned ({} runs each); success {:.1f} % -> "
                          "{:.1f} %",
                          start_held.cost, best_held.cost, t.held_out.runs,
                          100.0 * start_held.success_rate, 100.0 * best_held.success_rate);
  const std::string comment = fmt::format(
      "{}\nJ on the tuned-on missions: {} at the start, {} tuned ({} generations, {} "
      "candidates{})\nJ on the held-out missions: {}",
      t.made_by, FormatDouble(r.start_cost), FormatDouble(r.best_cost), r.generations,
      r.evaluations, r.interrupted ? ", interrupted" : "", held_out_text);
  if (!mpi.root()) return r.interrupted ? InterruptScope::exit_code() : 0;
  // An interrupted search never replaces an existing settings file.
  const std::string written = r.interrupted ? target.Partial() : o.out;
  WriteFileAtomically(written, GncSettingsToYaml(Written(r.best, t.space, t.start_file), comment));
  if (!r.interrupted) target.RemovePartial();
  if (o.json)
    PrintJson(o, t, r, start_held, best_held, written);
  else
    PrintText(o, t, r, held_out_text, written);
  if (r.interrupted) {
    std::fflush(stdout);
    fmt::print(
        stderr, "ugv tune: interrupted: {} holds the best of the {} candidates evaluated{}\n",
        written, r.evaluations, written == o.out ? "" : fmt::format(" (--out {} is kept)", o.out));
    return InterruptScope::exit_code();
  }
  return 0;
}

void AddTuneOptions(CLI::App& app, Options& o) {
  o.sim.mission = "obstacles";
  MissionOptionSpec spec;
  spec.mission_required = false;
  spec.parameter_help = true;
  spec.navigation = true;
  spec.seed_help = "Seed of the campaign's uncertainty draws and of the optimiser";
  spec.plant_help =
      "MODEL.json | twin (default as for simulate), or a comma-separated list: every candidate "
      "runs every mission on each plant with the same draws (robust to the plant model)";
  AddMissionOptions(app, o.sim, spec);
  app.get_option("--mission")
      ->description("Missions tuned on: comma-separated, each " + MissionHelp());
  app.get_option("--settings")
      ->description(
          "Settings YAML to start from (default: the controller's defaults and "
          "the first mission's APF values)");
  app.add_option("--bounds", o.bounds,
                 "Bounds YAML over the parameter tables' tuning bounds (listed below): bounds, "
                 "added or fixed parameters, cost weights (default: the tables' bounds)");
  app.add_option("--held-out", o.held_out,
                 "Missions the result is reported on, not tuned on (comma-separated)")
      ->capture_default_str();
  app.add_option("--runs", o.runs, "Monte-Carlo runs per mission and candidate")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--held-out-runs", o.held_out_runs,
                 "Runs per held-out mission (default: as --runs)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--generations", o.generations, "CMA-ES generations")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--population", o.population, "Candidates per generation (>= 5)")
      ->capture_default_str()
      ->check(CLI::Range(5, 100000));
  app.add_option("--sigma0", o.sigma0,
                 "Initial CMA-ES step, as a fraction of each parameter's range")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1.0));
  app.add_option("--uncertainty", o.uncertainty, "Uncertainty YAML (default: the built-in ranges)");
  app.add_option("--threads", o.threads,
                 "Worker threads per process (default: all cores, shared by the processes "
                 "mpirun starts on a host)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--out", o.out, "Settings YAML to write (the best so far after every generation)")
      ->required();
  app.add_flag("--json", o.json, "Print the result as one JSON object");
}

const bool kRegistered = RegisterCommand({
    "tune",
    "Tune a controller's settings and the APF gains jointly (CMA-ES over a Monte-Carlo cost); "
    "writes a settings YAML",
    43,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      AddTuneOptions(app, *o);
      return [o]() { return RunTune(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
