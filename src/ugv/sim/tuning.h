#pragma once
// Joint tuning of a controller's settings and the APF gains (docs/tuning.md).
//
// The tuned parameters and their bounds come from the parameter tables (the rows with
// tuning bounds of the controller's table, then of the APF's, in table order:
// DefaultTuneSpace), optionally overridden by a bounds file (LoadTuneSpace, --bounds);
// each is mapped to z in [0, 1]:
//   z = (x - lo) / (hi - lo)               linear
//   z = ln(x / lo) / ln(hi / lo)           log: true (lo > 0)
// and the box [0, 1]^n is searched by CMA-ES (pagmo2's cmaes, a derivative-free
// global optimiser; box bounds enforced, step size sigma0 in z units).
//
// Cost of a candidate theta: a Monte-Carlo sample average over M missions x N
// uncertainty draws, the same draws for every candidate of every generation
// (common random numbers: mission j, run r is RunMonteCarloSample(..., MixSeed(seed, j), r)),
// so J is a deterministic function of theta and candidates are compared on equal terms:
//   J(theta) = 1 / (M N) sum_{j, r} c_{j,r}
//   c = w_failure [not success]
//     + w_time      t / L                       t: time to goal, the mission timeout on failure
//     [s];
//                                               L: straight start-goal distance [m]
//     + w_cross     max |e_ct|                  [m]
//     + w_clearance max(0, c_safe - c_min)      c_min: minimum clearance to obstacle surfaces [m]
//     + w_effort    E / t                       E = sum (duty_L^2 + duty_R^2) Ts: mean squared duty
//     + w_chatter   TV / steps                  TV = sum |dv_c| + |domega_c|: mean command change
// A mission set not used for tuning (held out) shows whether the result generalises.
//
// Parallelism: every candidate's M N runs are spread over threads; a WorkShare
// gives this process one block of them and `combine` (e.g. an MPI all-reduce
// sum) merges the blocks of all processes, so the optimiser sees the same costs
// and takes the same path on every process and for any number of processes.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/simulator.h"
#include "ugv/sim/uncertainty.h"

namespace ugv {

/// Weights of the per-run cost c (see above); all >= 0.
struct TuneCostWeights {
  double failure = 10.0;           ///< w_failure, per failed run
  double time_s_per_m = 0.1;       ///< w_time [1 / (s/m)]
  double cross_track_m = 0.5;      ///< w_cross [1/m]
  double clearance_m = 2.0;        ///< w_clearance [1/m]
  double safe_clearance_m = 0.35;  ///< c_safe [m]
  double effort = 0.1;             ///< w_effort
  double chattering = 2.0;         ///< w_chatter
};

/// The per-run cost c of one finished run of `mission`.
double RunCost(const SimMetrics& m, const Mission& mission, const TuneCostWeights& w);

/// One tuned parameter: a controller setting or an APF parameter (apf == true).
struct TuneParameter {
  std::string name;
  bool apf = false;
  std::size_t index = 0;  ///< its row in the controller's or the APF's parameter table
  double lo = 0.0, hi = 0.0;
  bool log = false;
  double start = 0.0;  ///< its value at the start point (within [lo, hi])
  /// z in [0, 1] -> value, and back.
  double FromUnit(double z) const;
  double ToUnit(double x) const;
};

/// The search space for one controller.
struct TuneSpace {
  std::string controller;
  std::vector<TuneParameter> parameters;
  TuneCostWeights weights;
  GncConfig start;  ///< the start point: every setting of the controller and every APF value
};

/// The tables' space for `start.controller`: every row of its parameter table with tuning
/// bounds, then every such row of the APF's, in table order, default cost weights. Throws
/// InputError for a start value outside its bounds.
TuneSpace DefaultTuneSpace(const GncConfig& start);

/// DefaultTuneSpace with a bounds file over it (docs/tuning.md, "What is searched"):
///   version: 1
///   table_bounds: true     # false: only the entries below are searched, in file order
///   cost: {failure: 10, ...}
///   controllers: {smc: {q1: {lo: 0.1, hi: 2, log: true}, q2: fixed}}
///   apf: {k_att: {lo: 0.5, hi: 2}}
/// An entry replaces a parameter's bounds where it stands, adds one the table does not
/// search (after the table's), or (`fixed`) keeps it at its start value. Every section is
/// checked; only that of start.controller is used. Throws InputError naming the file and
/// key for: an unknown key, controller or setting, lo > hi, a bound outside the table's
/// range, log with lo <= 0, or a start value outside [lo, hi].
TuneSpace LoadTuneSpace(const std::string& path, const GncConfig& start);

/// The settings a decision vector z stands for (untuned values from space.start).
GncConfig SettingsAt(const TuneSpace& space, const std::vector<double>& z);

/// A Monte-Carlo evaluation campaign: missions x plants x runs, common random numbers
/// (the same uncertainty draws for every candidate, and for every plant of a mission).
/// More than one plant (e.g. the identified NARX and the twin) judges a candidate on each:
/// settings that only suit one plant model score badly on the other.
struct TuneCampaign {
  std::vector<Mission> missions;
  std::vector<PlantSpec> plants;  ///< >= 1
  UncertaintySpec uncertainty;
  int runs = 16;  ///< per mission, >= 1
  std::uint64_t seed = 1;
};

/// How the runs of an evaluation are executed.
struct TuneExecution {
  int threads = 0;  ///< per process; 0: all cores
  WorkShare share;  ///< this process's block of the runs
  /// Sums `values` element-wise over all processes (in place); none: one process.
  std::function<void(std::vector<double>&)> combine;
  const std::atomic<bool>* stop = nullptr;  ///< no new run once set
};

struct CampaignCost {
  double cost = 0.0;          ///< J
  double success_rate = 0.0;  ///< over all missions and runs
  int runs = 0;
  bool interrupted = false;  ///< stopped before every run finished (cost then meaningless)
};

/// J and the success rate of `settings` over a campaign (same result for any threads/shares):
/// every mission runs with its APF values and controller.
CampaignCost EvaluateCampaign(const GncConfig& settings, const TuneCampaign& campaign,
                              const TuneCostWeights& weights, const TuneExecution& execution);

struct TuneOptions {
  int generations = 20;    ///< >= 1
  int population = 12;     ///< CMA-ES lambda, >= 5
  double sigma0 = 0.2;     ///< initial step size in z units, in (0, 1]
  std::uint64_t seed = 1;  ///< the optimiser's randomness (the campaign has its own seed)
  /// After each generation (0 is the start population) on every process.
  std::function<void(const struct TuneGeneration&)> progress;
};

struct TuneGeneration {
  int generation = 0;
  int evaluations = 0;     ///< candidates evaluated so far
  double best_cost = 0.0;  ///< best J so far
  double generation_best = 0.0;
  double generation_mean = 0.0;
};

struct TuneResult {
  GncConfig best;
  double best_cost = 0.0;
  double start_cost = 0.0;  ///< J at the start point
  int generations = 0;      ///< completed after generation 0
  int evaluations = 0;
  bool interrupted = false;
  std::string termination;  ///< why it ended, in words
  std::vector<TuneGeneration> history;
};

/// CMA-ES over a campaign, one generation at a time.
class Tuner {
 public:
  Tuner(TuneSpace space, TuneCampaign campaign, TuneOptions options, TuneExecution execution);
  ~Tuner();
  Tuner(const Tuner&) = delete;
  Tuner& operator=(const Tuner&) = delete;
  /// Generation 0: the start point and population - 1 points around it (sigma0).
  void Initialise();
  /// One CMA-ES generation; false when the search ended instead (CMA-ES's tolerances
  /// reached, or interrupted).
  bool Step();
  TuneResult Result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Initialise, then Step until options.generations or the end; keeps the best candidate
/// fully evaluated (also when interrupted).
TuneResult Tune(const TuneSpace& space, const TuneCampaign& campaign, const TuneOptions& options,
                const TuneExecution& execution);

}  // namespace ugv
