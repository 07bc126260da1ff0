// Campaign speed: Monte-Carlo missions per minute and one generation of `ugv tune`
// (docs/benchmarks.md).

#include <benchmark/benchmark.h>

#include <string>

#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/montecarlo.h"
#include "ugv/sim/tuning.h"

namespace {

// `ugv montecarlo --mission obstacles` on the default plant (the NARX model) with
// Arg(0) threads, the planner and the EKF on (the default with obstacles); the counter is
// missions per second of wall time (x 60: per minute).
void MonteCarloObstacles(benchmark::State& state, const std::string& planner) {
  ugv::Mission m = ugv::BuiltinMission("obstacles");
  m.navigation.planner = planner;
  ugv::MonteCarloOptions o;
  o.plant = ugv::DefaultPlantSpec();
  o.runs = 200;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(ugv::RunMonteCarlo(m, o).success_rate);
  state.counters["missions"] = benchmark::Counter(
      1.0 * o.runs * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(o.plant.IsTwin() ? "twin" : "narx");
}
void BM_MonteCarloObstacles(benchmark::State& state) { MonteCarloObstacles(state, ""); }
BENCHMARK(BM_MonteCarloObstacles)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same with `--planner none`: the thesis's APF alone on odometry.
void BM_MonteCarloObstaclesApfAlone(benchmark::State& state) { MonteCarloObstacles(state, "none"); }
BENCHMARK(BM_MonteCarloObstaclesApfAlone)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One CMA-ES generation of `ugv tune --controller smc --mission obstacles --runs 8
// --population 12` with the parameter tables' bounds (13 parameters) on the default plant:
// 12 candidates x 8 missions, Arg(0) threads.
void BM_TuneGeneration(benchmark::State& state) {
  const ugv::TuneSpace space =
      ugv::DefaultTuneSpace({ugv::ResolveController("smc"), ugv::ApfParams{}});
  ugv::TuneCampaign campaign;
  campaign.missions = ugv::ResolveMissionSet("obstacles");
  campaign.plants = {ugv::DefaultPlantSpec()};
  campaign.runs = 8;
  ugv::TuneOptions options;
  options.population = 12;
  ugv::TuneExecution execution;
  execution.threads = static_cast<int>(state.range(0));
  ugv::Tuner tuner(space, campaign, options, execution);
  tuner.Initialise();
  for (auto _ : state) benchmark::DoNotOptimize(tuner.Step());
  state.SetLabel(campaign.plants.front().IsTwin() ? "twin" : "narx");
}
BENCHMARK(BM_TuneGeneration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
