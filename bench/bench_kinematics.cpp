#include <benchmark/benchmark.h>

#include "ugv/model/twin.h"

namespace {

void BM_TwinStep100ms(benchmark::State& state) {
  ugv::DevastatorTwin twin(ugv::LoadTwinParams(ugv::DefaultTwinParamsPath()), 1);
  for (auto _ : state) {
    twin.Step(9000, 8000, 0.1);
    benchmark::DoNotOptimize(twin.sensors());
  }
}
BENCHMARK(BM_TwinStep100ms);

}  // namespace
