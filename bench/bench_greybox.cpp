// Speed of grey-box models (figures in docs/benchmarks.md and docs/identification.md).

#include <benchmark/benchmark.h>

#include <string>

#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/greybox/greybox_file.h"
#include "ugv/sysid/greybox/greybox_fit.h"
#include "ugv/sysid/greybox/greybox_registry.h"

namespace ugv {
namespace {

const std::string kData = std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml";
const std::string kTanks =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/cascaded_tanks/dataBenchmark.csv";

GreyboxModel DefaultDevastator() {
  auto s = GreyboxStructureNamed("devastator-tracks", "bench");
  GreyboxModel m(s, 0.1, s->inputs(), s->outputs());
  m.set_initial_states(InitialStates::kFixed);
  return m;
}

// Free run of devastator-tracks (4 states, RK4 x25 per sample) over a
// validation experiment at the structure's default parameters; items = samples.
void BM_GreyboxSimulate(benchmark::State& state) {
  const GreyboxModel m = DefaultDevastator();
  const RoleSplit data = LoadManifestData(kData);
  const Experiment& e = data.validation.experiments().front();
  for (auto _ : state) benchmark::DoNotOptimize(m.Simulate(e));
  state.SetItemsProcessed(state.iterations() * e.samples());
}
BENCHMARK(BM_GreyboxSimulate)->Unit(benchmark::kMillisecond);

// One GreyboxPlant::Step of devastator-tracks (the simulator's plant call).
void BM_GreyboxPlantStep(benchmark::State& state) {
  GreyboxPlant plant(DefaultDevastator());
  double pwm = 0.0;
  for (auto _ : state) {
    pwm = pwm > 12000.0 ? -12000.0 : pwm + 37.0;
    benchmark::DoNotOptimize(plant.Step({pwm, 0.9 * pwm}));
  }
}
BENCHMARK(BM_GreyboxPlantStep)->Unit(benchmark::kMicrosecond);

// The whole cascaded-tanks fit of docs/identification.md (default options:
// initial states fitted, windows 256 then the whole record, 25 iterations per stage).
void BM_GreyboxFitCascadedTanks(benchmark::State& state) {
  DataSource src;
  src.path = kTanks;
  src.inputs = {"uEst"};
  src.outputs = {"yEst"};
  src.sample_time_s = 4.0;
  const RoleSplit data = LoadDataSource(src);
  for (auto _ : state) {
    auto s = GreyboxStructureNamed("cascaded-tanks", "bench");
    GreyboxModel m(s, 4.0, data.estimation.inputs(), data.estimation.outputs());
    m.set_initial_states(InitialStates::kFit);
    benchmark::DoNotOptimize(FitGreybox(m, data.estimation));
  }
}
BENCHMARK(BM_GreyboxFitCascadedTanks)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace ugv
