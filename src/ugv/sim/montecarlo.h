#pragma once
// Monte-Carlo robustness runs (docs/simulation.md): N missions, each with its own draw of
// plant and sensor uncertainty and its own noise seed, spread over all cores
// with std::thread. Run i uses seed MixSeed(seed, i) whatever thread runs it
// and results are kept by index, so the summary is identical for a seed on
// any number of threads.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ugv/sim/simulator.h"

namespace ugv {

struct MonteCarloOptions {
  std::string controller = "smc";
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

/// Nearest-rank percentile of `values` (q in [0, 1]); 0 for an empty set.
double Percentile(std::vector<double> values, double q);

}  // namespace ugv
