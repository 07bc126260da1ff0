// Speed of the identification (figures and targets in docs/identification.md).

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "ugv/core/rng.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/model_file.h"
#include "ugv/sysid/narx/fit.h"

namespace ugv {
namespace {

const std::string kModel = std::string(UGV_SOURCE_DIR) + "/data/models/devastator_narx_thesis.json";
const std::string kData = std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml";

// One PlantModel::Step of the thesis-preset NARX (both outputs, 77 + 87 units).
void BM_NarxOneStep(benchmark::State& state) {
  ModelPlant plant(LoadModel(kModel));
  double pwm = 0.0;
  for (auto _ : state) {
    pwm = pwm > 12000.0 ? -12000.0 : pwm + 37.0;
    benchmark::DoNotOptimize(plant.Step({pwm, 0.9 * pwm}));
  }
}
BENCHMARK(BM_NarxOneStep);

// Free-run simulation of a validation experiment; items = samples.
void BM_NarxSimulate(benchmark::State& state) {
  const NarxModel model = LoadModel(kModel);
  const RoleSplit data = LoadManifestData(kData);
  const Experiment& e = data.validation.experiments().front();
  for (auto _ : state) benchmark::DoNotOptimize(model.Simulate(e.u, e.y));
  state.SetItemsProcessed(state.iterations() * e.samples());
}
BENCHMARK(BM_NarxSimulate)->Unit(benchmark::kMillisecond);

// One value-only evaluation of the left-wheel map (wavelet network, 77 units,
// q = 5), the work of one output and sample in Simulate, cycling over the
// one-step regressors of the validation experiment.
void BM_NarxMapEvaluate(benchmark::State& state) {
  const NarxModel model = LoadModel(kModel);
  const RoleSplit data = LoadManifestData(kData);
  const Experiment& e = data.validation.experiments().front();
  const auto& terms = model.layout().terms(0);
  const std::size_t n = terms.size();
  std::vector<double> x;  // one regressor after the other
  for (Eigen::Index t = model.layout().max_lag(); t < e.u.rows(); ++t)
    for (const auto& term : terms)
      x.push_back(term.is_output ? e.y(t - term.lag, term.channel)
                                 : e.u(t - term.lag, term.channel));
  const std::size_t rows = x.size() / n;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.map(0).Evaluate(x.data() + k * n));
    k = k + 1 == rows ? 0 : k + 1;
  }
}
BENCHMARK(BM_NarxMapEvaluate);

// The full `ugv identify --preset thesis` fit on the default dataset (2 threads).
void BM_NarxFitThesis(benchmark::State& state) {
  const RoleSplit data = LoadManifestData(kData);
  NarxFitOptions o;
  o.units = {77, 87};
  for (auto _ : state)
    benchmark::DoNotOptimize(FitNarx(data.estimation, NarxOrders::ThesisPreset(), o));
}
BENCHMARK(BM_NarxFitThesis)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// MIMO ARX (thesis orders) on 10^5 samples in 10 experiments.
void BM_ArxFit100k(benchmark::State& state) {
  Dataset d(0.1, {{"u1", ""}, {"u2", ""}}, {{"y1", ""}, {"y2", ""}});
  Rng rng(5);
  for (int k = 0; k < 10; ++k) {
    Experiment e{"e", Eigen::MatrixXd(10000, 2), Eigen::MatrixXd::Zero(10000, 2), 0.0, ""};
    for (Eigen::Index t = 0; t < 10000; ++t) e.u.row(t) << rng.Normal(), rng.Normal();
    for (Eigen::Index t = 2; t < 10000; ++t)
      e.y.row(t) << 0.8 * e.y(t - 1, 0) + e.u(t - 1, 0) + 0.1 * e.u(t, 1) + 0.01 * rng.Normal(),
          0.7 * e.y(t - 1, 1) + e.u(t - 1, 1) - 0.1 * e.u(t, 0) + 0.01 * rng.Normal();
    d.Add(std::move(e));
  }
  for (auto _ : state) benchmark::DoNotOptimize(FitArx(d, NarxOrders::ThesisPreset()));
  state.SetItemsProcessed(state.iterations() * d.TotalSamples());
}
BENCHMARK(BM_ArxFit100k)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ugv
