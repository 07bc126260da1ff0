#include "ugv/sim/montecarlo.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "ugv/core/error.h"
#include "ugv/sim/recording.h"

namespace ugv {
namespace {

Statistic Summarise(const std::vector<double>& v, double tail_q = 0.95) {
  Statistic s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  s.p95 = Percentile(v, tail_q);
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

}  // namespace

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const std::size_t idx =
      static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
  return values[idx];
}

int WorkShare::Begin(int n) const {
  return static_cast<int>(static_cast<long long>(n) * index / count);
}

int WorkShare::End(int n) const {
  return static_cast<int>(static_cast<long long>(n) * (index + 1) / count);
}

int ParallelFor(int begin, int end, int threads, const std::function<void(int)>& job,
                const std::atomic<bool>* stop) {
  const int n = std::max(0, end - begin);
  const int used = std::max(
      1,
      std::min(n, threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency())));
  std::atomic<int> next{begin};
  std::mutex mutex;  // guards the first error
  std::exception_ptr error;
  auto worker = [&]() {
    for (int i = next.fetch_add(1); i < end; i = next.fetch_add(1)) {
      if (stop != nullptr && stop->load()) return;
      try {
        job(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        next.store(end);
        return;
      }
    }
  };
  if (used == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < used; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
  return used;
}

SimMetrics RunMonteCarloSample(const Mission& mission, const ControllerConfig& controller,
                               const PlantSpec& plant, const UncertaintySpec& uncertainty,
                               std::uint64_t seed, int i) {
  const std::uint64_t run_seed = MixSeed(seed, static_cast<std::uint64_t>(i));
  Rng rng(run_seed);
  SimOptions sim;
  sim.plant = plant;
  sim.uncertainty = DrawUncertainty(uncertainty, rng);
  sim.seed = MixSeed(run_seed, 1);
  sim.record = false;
  return RunMission(mission, controller, sim).metrics;
}

MonteCarloSummary RunMonteCarlo(const Mission& mission, const MonteCarloOptions& o) {
  if (o.runs < 1) throw InputError(fmt::format("number of runs {} must be >= 1", o.runs));
  if (o.share.count < 1 || o.share.index < 0 || o.share.index >= o.share.count)
    throw InputError(
        fmt::format("work share {} of {} is out of range", o.share.index, o.share.count));
  ValidateUncertainty(o.uncertainty, "uncertainty");
  // Resolved once (an unknown name or setting fails before any thread starts).
  const ControllerConfig controller = MissionController(mission, o.controller);
  // The costmap and the first plan, built once for every run (a no-op when prepared).
  Mission prepared = mission;
  PrepareNavigation(prepared);
  std::vector<SimMetrics> per_run(static_cast<std::size_t>(o.runs));
  const int begin = o.share.Begin(o.runs), end = o.share.End(o.runs);
  std::atomic<int> done{0};
  std::mutex mutex;  // serialises progress callbacks
  const auto start = std::chrono::steady_clock::now();
  const int threads = ParallelFor(
      begin, end, o.threads,
      [&](int i) {
        per_run[static_cast<std::size_t>(i)] =
            RunMonteCarloSample(prepared, controller, o.plant, o.uncertainty, o.seed, i);
        const int d = done.fetch_add(1) + 1;
        if (o.progress) {
          std::lock_guard<std::mutex> lock(mutex);
          o.progress(d, end - begin);
        }
      },
      o.stop);
  MonteCarloSummary summary = SummariseRuns(std::move(per_run));
  summary.threads = threads;
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

MonteCarloSummary SummariseRuns(std::vector<SimMetrics> per_run) {
  MonteCarloSummary summary;
  summary.requested_runs = static_cast<int>(per_run.size());
  summary.per_run = std::move(per_run);
  std::vector<double> time, max_ct, rms_ct, final_d, clearance, tv;
  for (const SimMetrics& m : summary.per_run) {
    if (m.termination == Termination::kRunning) continue;  // not run (stopped)
    ++summary.runs;
    switch (m.termination) {
      case Termination::kGoal:
        ++summary.goal;
        break;
      case Termination::kCollision:
        ++summary.collision;
        break;
      case Termination::kTimeout:
        ++summary.timeout;
        break;
      case Termination::kStuck:
        ++summary.stuck;
        break;
      case Termination::kPlantFault:
        ++summary.plant_fault;
        break;
      case Termination::kRunning:
        break;
    }
    if (m.success) {
      ++summary.successes;
      time.push_back(m.time_s);
    }
    max_ct.push_back(m.max_abs_cross_track_m);
    rms_ct.push_back(m.rms_cross_track_m);
    final_d.push_back(m.final_distance_m);
    if (std::isfinite(m.min_clearance_m)) clearance.push_back(m.min_clearance_m);
    tv.push_back(m.command_total_variation);
  }
  summary.partial = summary.runs < summary.requested_runs;
  summary.success_rate =
      summary.runs > 0 ? static_cast<double>(summary.successes) / summary.runs : 0.0;
  summary.time_to_goal_s = Summarise(time);
  summary.max_abs_cross_track_m = Summarise(max_ct);
  summary.rms_cross_track_m = Summarise(rms_ct);
  summary.final_distance_m = Summarise(final_d);
  summary.min_clearance_m = Summarise(clearance, 0.05);
  summary.command_total_variation = Summarise(tv);
  return summary;
}

}  // namespace ugv
