// Speed of polynomial NARX (FROLS), the automatic model choice and
// simulation-error training on a long record (figures in docs/identification.md).

#include <benchmark/benchmark.h>

#include <fstream>
#include <string>

#include "ugv/sysid/auto_select.h"
#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/narx/fit.h"
#include "ugv/sysid/polynomial/polynomial_search.h"

namespace ugv {
namespace {

const std::string kBench = std::string(UGV_SOURCE_DIR) + "/data/benchmarks/";

Dataset Load(const std::string& file, const std::string& u, const std::string& y, double ts) {
  DataSource src;
  src.path = kBench + file;
  src.inputs = {u};
  src.outputs = {y};
  src.sample_time_s = ts;
  return LoadDataSource(src).estimation;
}

// SysIdentPy's DC-motor case study (ylag = xlag = 5, degree 2, BIC, forgetting
// 0.98) on its 500 estimation samples: SysIdentPy reports 1.4-3.3 s for this fit.
void BM_FrolsDcMotor(benchmark::State& state) {
  const Dataset est = Load("dc_motor_generator/generator_d500.csv", "uEst", "yEst", 1.0);
  NarxFitOptions o;
  o.nonlinearity = NonlinearityType::kPolynomial;
  o.polynomial.forgetting = 0.98;
  for (auto _ : state)
    benchmark::DoNotOptimize(FitNarx(est, NarxOrders::Uniform(1, 1, 5, 5, 1), o));
}
BENCHMARK(BM_FrolsDcMotor)->Unit(benchmark::kMillisecond);

// The polynomial structure search (degrees 1-3, lags 1-5, both pools) on the DC motor.
void BM_PolynomialSearchDcMotor(benchmark::State& state) {
  const Dataset est = Load("dc_motor_generator/generator_d500.csv", "uEst", "yEst", 1.0);
  for (auto _ : state)
    benchmark::DoNotOptimize(ChoosePolynomial(est, NarxFitOptions{}, OrderSearch{}));
}
BENCHMARK(BM_PolynomialSearchDcMotor)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// `ugv identify` with no structure flags on Cascaded Tanks (four families).
void BM_AutoCascadedTanks(benchmark::State& state) {
  const Dataset est = Load("cascaded_tanks/dataBenchmark.csv", "uEst", "yEst", 4.0);
  for (auto _ : state)
    benchmark::DoNotOptimize(IdentifyAuto(est, DefaultFamilies(NarxFitOptions{}), OrderSearch{}));
}
BENCHMARK(BM_AutoCascadedTanks)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// Simulation-error training (sigmoid network, 8 units, na = nb = 2, nk = 1) on
// a record of 25 000 samples: the DC-motor generator's raw signals (500 000
// samples) at every 20th sample, one continuous experiment.
void BM_SimulationErrorLongRecord(benchmark::State& state) {
  std::ifstream xs(kBench + "dc_motor_generator/x_cc.csv"),
      ys(kBench + "dc_motor_generator/y_cc.csv");
  std::string a, b;
  std::getline(xs, a);  // the first line is a header in the case study's reading
  std::getline(ys, b);
  Experiment e;
  e.name = "generator";
  e.u.resize(25000, 1);
  e.y.resize(25000, 1);
  for (int i = 0, k = 0; k < 25000 && std::getline(xs, a) && std::getline(ys, b); ++i)
    if (i % 20 == 0) {
      e.u(k, 0) = std::stod(a);
      e.y(k, 0) = std::stod(b);
      ++k;
    }
  Dataset d(0.001, {{"u", "V"}}, {{"y", ""}});
  d.Add(std::move(e));
  NarxFitOptions o;
  o.nonlinearity = NonlinearityType::kSigmoidnet;
  o.units = {8};
  o.focus = Focus::kSimulation;
  for (auto _ : state) benchmark::DoNotOptimize(FitNarx(d, NarxOrders::Uniform(1, 1, 2, 2, 1), o));
  state.SetItemsProcessed(state.iterations() * 25000);
}
BENCHMARK(BM_SimulationErrorLongRecord)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace ugv
