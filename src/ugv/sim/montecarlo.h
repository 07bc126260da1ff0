#pragma once
// Monte-Carlo robustness runs (docs/simulation.md): N missions, each with its own draw of
// plant and sensor uncertainty and its own noise seed, spread over all cores
// with std::thread. Run i uses seed MixSeed(seed, i) whatever thread runs it
// and results are kept by index, so the summary is identical for a seed on
// any number of threads, and on any number of processes: a WorkShare runs one
// contiguous block of the run indices, the blocks are gathered and summarised
// by SummariseRuns (the MPI layer of the CLI does this, docs/tuning.md).

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sim/simulator.h"

namespace ugv {

/// The part of n jobs one of `count` processes runs: the contiguous block [Begin(n), End(n)).
struct WorkShare {
  int index = 0;  ///< this process, in [0, count)
  int count = 1;  ///< >= 1
  int Begin(int n) const;
  int End(int n) const;
};

/// Runs job(i) for every i in [begin, end) on `threads` threads (0: all cores, never more
/// than the jobs); takes no new job once *stop is set (when given); rethrows the first
/// exception a job threw. Returns the number of threads used.
int ParallelFor(int begin, int end, int threads, const std::function<void(int)>& job,
                const std::atomic<bool>* stop = nullptr);

struct MonteCarloOptions {
  std::string controller = "smc";  ///< resolved once against the mission (MissionController)
  PlantSpec plant;
  UncertaintySpec uncertainty;
  int runs = 500;  ///< >= 1
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: std::thread::hardware_concurrency()
  /// Called (from worker threads, serialised) after each finished run with (done, total).
  std::function<void(int, int)> progress;
  /// When set (e.g. by SIGINT), no new run starts; the summary covers the runs
  /// that finished and says it is partial.
  const std::atomic<bool>* stop = nullptr;
  /// The runs this process does; the others stay unrun (kRunning) in per_run.
  WorkShare share;
};

/// Mean and 95th percentile (nearest rank) of one metric over the runs.
struct Statistic {
  double mean = 0.0;
  double p95 = 0.0;
  double max = 0.0;
  int count = 0;  ///< runs the statistic is taken over
};

struct MonteCarloSummary {
  int runs = 0;            ///< runs completed (and summarised)
  int requested_runs = 0;  ///< MonteCarloOptions::runs
  bool partial = false;    ///< stopped before every requested run finished
  int successes = 0;
  double success_rate = 0.0;
  int goal = 0, collision = 0, timeout = 0, stuck = 0, plant_fault = 0;
  Statistic time_to_goal_s;         ///< over successful runs
  Statistic max_abs_cross_track_m;  ///< over all runs
  Statistic rms_cross_track_m;
  Statistic final_distance_m;
  Statistic
      min_clearance_m;  ///< over runs with obstacles (p95 is the 5th percentile: the bad tail)
  Statistic command_total_variation;
  double wall_time_s = 0.0;
  int threads = 0;
  std::vector<SimMetrics> per_run;  ///< by run index (termination kRunning: not run)
};

MonteCarloSummary RunMonteCarlo(const Mission& mission, const MonteCarloOptions& options);

/// Run i of a campaign with `seed`: uncertainty drawn from Rng(MixSeed(seed, i)), plant
/// and sensor noise seeded by MixSeed(MixSeed(seed, i), 1), with the controller resolved
/// once for the campaign (e.g. MissionController(mission, name)).
SimMetrics RunMonteCarloSample(const Mission& mission, const ControllerConfig& controller,
                               const PlantSpec& plant, const UncertaintySpec& uncertainty,
                               std::uint64_t seed, int i);

/// The statistics over per_run (entries with termination kRunning were not run);
/// requested_runs is per_run.size(); wall_time_s and threads are left 0.
MonteCarloSummary SummariseRuns(std::vector<SimMetrics> per_run);

/// Nearest-rank percentile of `values` (q in [0, 1]); 0 for an empty set.
double Percentile(std::vector<double> values, double q);

}  // namespace ugv
