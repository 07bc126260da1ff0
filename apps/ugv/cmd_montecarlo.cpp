// ugv montecarlo: robustness of one controller over plant and sensor uncertainty.

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "command.h"
#include "interrupt.h"
#include "mpi_campaign.h"
#include "sim_options.h"
#include "sim_report.h"
#include "ugv/sim/montecarlo.h"

namespace ugv::cli {
namespace {

struct Options {
  MissionFlags sim;
  int runs = 500;
  std::string uncertainty;
  int threads = 0;
  bool json = false;
};

// A statistic over no run has no value: null, not 0.
nlohmann::json StatJson(const Statistic& s, const char* tail_name = "p95") {
  nlohmann::json j;
  j["mean"] = s.count > 0 ? nlohmann::json(s.mean) : nlohmann::json(nullptr);
  j[tail_name] = s.count > 0 ? nlohmann::json(s.p95) : nlohmann::json(nullptr);
  j["count"] = s.count;
  return j;
}

// "mean 1.23 s, p95 2.34 s" with the given precision, or "- (no run)" over no run.
std::string StatText(const Statistic& s, int digits, const char* unit, const char* tail = "p95") {
  if (s.count == 0) return "- (no run)";
  return fmt::format("mean {:.{}f} {}, {} {:.{}f} {}", s.mean, digits, unit, tail, s.p95, digits,
                     unit);
}

nlohmann::json SummaryJson(const std::string& mission, const MonteCarloOptions& mc,
                           const std::string& plant, const MonteCarloSummary& s) {
  nlohmann::json j;
  j["mission"] = mission;
  j["controller"] = mc.controller;
  j["plant"] = plant;
  j["runs"] = s.runs;
  j["requested_runs"] = s.requested_runs;
  j["partial"] = s.partial;
  j["seed"] = mc.seed;
  j["success_rate"] = s.success_rate;
  j["successes"] = s.successes;
  j["terminations"] = TerminationsJson(s.per_run);
  j["stuck_causes"] = StuckCausesJson(s.per_run);
  j["time_to_goal_s"] = StatJson(s.time_to_goal_s);
  j["max_abs_cross_track_m"] = StatJson(s.max_abs_cross_track_m);
  j["rms_cross_track_m"] = StatJson(s.rms_cross_track_m);
  j["final_distance_m"] = StatJson(s.final_distance_m);
  j["min_clearance_m"] =
      s.min_clearance_m.count > 0 ? StatJson(s.min_clearance_m, "p05") : nlohmann::json(nullptr);
  j["command_total_variation"] = StatJson(s.command_total_variation);
  j["threads"] = s.threads;
  j["processes"] = MpiCampaign::Get().size();
  j["wall_time_s"] = s.wall_time_s;
  j["missions_per_minute"] = s.wall_time_s > 0 ? 60.0 * s.runs / s.wall_time_s : 0.0;
  return j;
}

void PrintSummary(const std::string& mission, const MonteCarloOptions& mc, const std::string& plant,
                  const MonteCarloSummary& s) {
  fmt::print(
      "mission {} / controller {} / plant {}: {} runs{}, seed {}, {} threads{}, {:.1f} s "
      "({:.0f} missions/min)\n",
      mission, mc.controller, plant, s.runs,
      s.partial ? fmt::format(" (PARTIAL: interrupted, {} requested)", s.requested_runs)
                : std::string(),
      mc.seed, s.threads,
      MpiCampaign::Get().size() > 1 ? fmt::format(" x {} processes", MpiCampaign::Get().size())
                                    : std::string(),
      s.wall_time_s, s.wall_time_s > 0 ? 60.0 * s.runs / s.wall_time_s : 0.0);
  fmt::print(
      "  success rate          {:.1f} % (goal {}, collision {}, timeout {}, stuck {}, "
      "plant fault {})\n",
      100.0 * s.success_rate, s.goal, s.collision, s.timeout, s.stuck, s.plant_fault);
  if (s.stuck > 0) fmt::print("  stuck because         {}\n", StuckCausesText(s.per_run));
  fmt::print("  time to goal          {}\n", StatText(s.time_to_goal_s, 2, "s"));
  fmt::print("  max |cross-track|     {}\n", StatText(s.max_abs_cross_track_m, 4, "m"));
  fmt::print("  rms cross-track       {}\n", StatText(s.rms_cross_track_m, 4, "m"));
  fmt::print("  final distance (true) {}\n", StatText(s.final_distance_m, 4, "m"));
  if (s.min_clearance_m.count > 0)
    fmt::print("  min clearance         {}\n", StatText(s.min_clearance_m, 3, "m", "p05"));
}

// The campaign options of the command line (the controller and plant as SetupFromFlags gives).
MonteCarloOptions CampaignOptions(const Options& o, const SimSetup& setup) {
  MonteCarloOptions mc;
  mc.controller = setup.options.controller;
  mc.plant = setup.options.plant;
  if (!o.uncertainty.empty()) mc.uncertainty = LoadUncertainty(o.uncertainty);
  mc.runs = o.runs;
  mc.seed = o.sim.seed;
  const MpiCampaign& mpi = MpiCampaign::Get();
  mc.threads = o.threads > 0 ? o.threads : mpi.DefaultThreads();
  mc.share = mpi.share();
  if (!o.json && mpi.root()) {
    mc.progress = [](int done, int total) {
      if (done % 100 == 0 || done == total) std::fprintf(stderr, "\r%d/%d runs", done, total);
      if (done == total) std::fprintf(stderr, "\n");
    };
  }
  return mc;
}

// What the missions of a run add up to (for a set's total and the exit status).
struct CampaignTotals {
  std::vector<SimMetrics> all;
  nlohmann::json per_mission = nlohmann::json::array();
  int runs = 0, requested = 0, plant_faults = 0;
  bool partial = false;
  double wall_s = 0.0;
};

// RunMonteCarlo on one process, or its block of each and the root's summary of all blocks.
MonteCarloSummary RunOnEveryProcess(const Mission& mission, const MonteCarloOptions& mc) {
  const MpiCampaign& mpi = MpiCampaign::Get();
  const auto start = std::chrono::steady_clock::now();
  MonteCarloSummary s = RunMonteCarlo(mission, mc);
  if (mpi.size() > 1) {
    // The blocks of every process, summarised on the root as one process would.
    std::vector<SimMetrics> per_run = std::move(s.per_run);
    mpi.GatherRuns(per_run);
    const int threads = s.threads;
    s = SummariseRuns(std::move(per_run));
    s.threads = threads;
    s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return s;
}

// One mission's summary into the totals, reported (the root only).
void ReportMission(const Options& o, bool set, const Mission& mission, const MonteCarloOptions& mc,
                   const std::string& plant, const MonteCarloSummary& s, CampaignTotals& t) {
  if (s.partial && !o.json) std::fprintf(stderr, "\n");
  t.runs += s.runs;
  t.requested += s.requested_runs;
  t.plant_faults += s.plant_fault;
  t.partial = s.partial;
  t.wall_s += s.wall_time_s;
  for (const SimMetrics& m : s.per_run)
    if (m.termination != Termination::kRunning) t.all.push_back(m);
  if (o.json) {
    const nlohmann::json j = SummaryJson(mission.name, mc, plant, s);
    if (!set)
      fmt::print("{}\n", j.dump());
    else
      t.per_mission.push_back(j);
  } else if (set) {
    const std::string causes = StuckCausesText(s.per_run);
    fmt::print("  {:<36} success {:5.1f} % (goal {}, collision {}, timeout {}, stuck {}{})\n",
               mission.name, 100.0 * s.success_rate, s.goal, s.collision, s.timeout, s.stuck,
               causes.empty() ? std::string() : ": " + causes);
  } else {
    PrintSummary(mission.name, mc, plant, s);
  }
}

void ReportSetTotal(const Options& o, const MonteCarloOptions& mc, const std::string& plant,
                    std::size_t missions, const CampaignTotals& t) {
  int successes = 0;
  for (const SimMetrics& m : t.all) successes += m.success;
  const double rate = t.all.empty() ? 0.0 : static_cast<double>(successes) / t.all.size();
  if (o.json) {
    nlohmann::json j;
    j["mission_set"] = o.sim.mission;
    j["controller"] = mc.controller;
    j["plant"] = plant;
    j["seed"] = mc.seed;
    j["runs_per_mission"] = mc.runs;
    j["partial"] = t.partial;
    j["missions"] = t.per_mission;
    j["total"] = {{"missions", t.per_mission.size()},
                  {"runs", t.all.size()},
                  {"successes", successes},
                  {"success_rate", rate},
                  {"terminations", TerminationsJson(t.all)},
                  {"stuck_causes", StuckCausesJson(t.all)},
                  {"wall_time_s", t.wall_s}};
    fmt::print("{}\n", j.dump());
  } else {
    const std::string causes = StuckCausesText(t.all);
    fmt::print("total: {} of {} runs reached the goal ({:.1f} %) over {} missions{}{}\n", successes,
               t.all.size(), 100.0 * rate, missions,
               causes.empty() ? std::string() : "; stuck: " + causes,
               t.partial ? " (PARTIAL: interrupted)" : "");
  }
}

int RunCampaign(const Options& o) {
  const SimSetup setup = SetupFromFlags("montecarlo", o.sim);
  const bool set = setup.mission_set;
  MonteCarloOptions mc = CampaignOptions(o, setup);
  const MpiCampaign& mpi = MpiCampaign::Get();
  InterruptScope interrupt;
  mc.stop = InterruptScope::flag();
  const std::string plant = mc.plant.IsTwin() ? "twin" : mc.plant.source;
  CampaignTotals totals;
  if (set && !o.json)
    fmt::print("mission set {} / controller {} / plant {}: {} runs per mission, seed {}\n",
               o.sim.mission, mc.controller, plant, mc.runs, mc.seed);
  for (const Mission& mission : setup.missions) {
    if (totals.partial) break;
    const MonteCarloSummary s = RunOnEveryProcess(mission, mc);
    if (!mpi.root()) continue;  // the root reports; the others take part in every gather
    ReportMission(o, set, mission, mc, plant, s, totals);
    if (o.json && !set) break;
  }
  if (!mpi.root()) return InterruptScope::requested() ? InterruptScope::exit_code() : 0;
  if (set) ReportSetTotal(o, mc, plant, setup.missions.size(), totals);
  if (totals.plant_faults > 0)
    std::fprintf(stderr,
                 "ugv montecarlo: warning: in %d of %d runs the plant returned a non-finite "
                 "wheel speed (its free run diverged under the drawn uncertainty)\n",
                 totals.plant_faults, totals.runs);
  if (totals.partial) {
    std::fflush(stdout);
    std::fprintf(stderr,
                 "ugv montecarlo: interrupted: the statistics cover the %d of %d runs that "
                 "finished\n",
                 totals.runs, totals.requested);
    return InterruptScope::exit_code();
  }
  return 0;
}

const bool kRegistered = RegisterCommand({
    "montecarlo",
    "Monte-Carlo robustness: N missions over motor gain, dead zone, slip and sensor-noise "
    "uncertainty",
    42,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      MissionOptionSpec spec;
      spec.mission_sets = true;
      spec.navigation = true;
      spec.seed_help = "Seed: run i uses a sub-seed of it";
      AddMissionOptions(app, o->sim, spec);
      app.add_option("--runs", o->runs, "Number of missions (for a set: per mission)")
          ->capture_default_str()
          ->check(CLI::Range(1, 10000000));
      app.add_option(
          "--uncertainty", o->uncertainty,
          "Uncertainty YAML (default: the built-in ranges, as config/missions/uncertainty.yaml)");
      app.add_option("--threads", o->threads,
                     "Worker threads per process (default: all cores, shared by the processes "
                     "mpirun starts on a host)")
          ->check(CLI::Range(0, 1024));
      app.add_flag("--json", o->json, "Print the summary as one JSON object");
      return [o]() { return RunCampaign(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
