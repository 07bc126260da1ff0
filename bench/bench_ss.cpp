// Speed of the neural state-space models (figures in docs/identification.md,
// "Neural state space"): one training step (forward and reverse-mode backward
// through T RK4 steps) and the whole Cascaded Tanks fit.

#include <benchmark/benchmark.h>

#include <string>

#include "ugv/core/rng.h"
#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/ss/ss_fit.h"

namespace ugv {
namespace {

const std::string kTanks =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/cascaded_tanks/dataBenchmark.csv";

Dataset Tanks() {
  Dataset d(4.0, {{"uEst", ""}}, {{"yEst", ""}});
  d.Add(ExperimentFromCsv(kTanks, {"uEst"}, {"yEst"}, 4.0));
  return d;
}

// One mini-batch gradient: 64 subsequences of T = 82 steps, 2 states, 16 + 16
// tanh units, RK4 (the Cascaded Tanks default); items = subsequence steps.
void BM_SsBatchGradient(benchmark::State& state) {
  SsShape shape;
  shape.nx = 2, shape.nu = 1, shape.ny = 1, shape.window = 5, shape.step = 0.1;
  const SsNet net(shape, 1);
  const Dataset d = Tanks();
  const Eigen::MatrixXd yn = d.experiments()[0].y, un = d.experiments()[0].u / 5.0;
  constexpr int kBatch = 64, kSteps = 82;
  for (auto _ : state) {
    SsParameters g = net.params().ZerosLike();
    Eigen::MatrixXd z(shape.encoder_inputs(), kBatch), anchor(shape.nx, kBatch);
    for (int b = 0; b < kBatch; ++b)
      net.EncoderInputAt(yn, un, 5 + 10 * b, z.col(b), anchor.col(b));
    SsTape tape;
    Eigen::MatrixXd x = net.Encode(z, anchor, &tape), u(1, kBatch);
    std::vector<Eigen::MatrixXd> us;
    for (int t = 0; t < kSteps; ++t) {
      net.Output(x, &tape);
      for (int b = 0; b < kBatch; ++b) u(0, b) = un(5 + 10 * b + t, 0);
      us.push_back(u);
      if (t + 1 < kSteps) x = net.Advance(x, u, &tape);
    }
    Eigen::MatrixXd dx = Eigen::MatrixXd::Zero(shape.nx, kBatch);
    const Eigen::MatrixXd dy = Eigen::MatrixXd::Constant(1, kBatch, 1e-3);
    for (int t = kSteps - 1; t >= 0; --t) {
      const auto st = static_cast<std::size_t>(t);
      if (t + 1 < kSteps) dx = net.AdvanceBackward(tape, st, us[st], dx, &g);
      dx += net.OutputBackward(tape, st, dy, &g);
    }
    net.EncodeBackward(tape, dx, &g);
    benchmark::DoNotOptimize(g.A.data());
  }
  state.SetItemsProcessed(state.iterations() * kBatch * kSteps);
}
BENCHMARK(BM_SsBatchGradient)->Unit(benchmark::kMillisecond);

// `ugv identify --model ss` on the Cascaded Tanks estimation record (the
// default options, 3 starts, seed 1); arg = threads.
void BM_SsFitCascadedTanks(benchmark::State& state) {
  IdentifyRequest r;
  r.family = "ss";
  r.options = {{"threads", std::to_string(state.range(0))}};
  r.data.estimation = Tanks();
  for (auto _ : state) benchmark::DoNotOptimize(Identify(r));
}
BENCHMARK(BM_SsFitCascadedTanks)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace
}  // namespace ugv
