// Fuzz target: the model file reader of every registered family
// (LoadIdentifiedModel: JSON, the header, a NARX's orders, channels and maps
// of every nonlinearity, a grey box's structure, parameters and states), then
// what a loaded model is used for: a 2x2 model as the simulator's plant (a few
// steps), any other run over a short record (one-step predictions and the free
// run). The input is the file.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/sysid/identify.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("model.json", data, size);
  ugv::fuzz::Expect("LoadIdentifiedModel", [&] {
    const auto model = ugv::LoadIdentifiedModel(path);
    const auto nu = static_cast<Eigen::Index>(model->inputs().size());
    const auto ny = static_cast<Eigen::Index>(model->outputs().size());
    if (nu == 2 && ny == 2) {
      const auto plant = model->MakePlant();
      for (int k = 0; k < 6; ++k) plant->Step({k < 3 ? 4000.0 : -2500.0, 3000.0});
      plant->Reset();
      plant->Step({1000.0, -1000.0});
    } else if (nu > 0 && ny > 0 && nu <= 64 && ny <= 64) {
      const Eigen::Index n = 8;
      ugv::Experiment x;
      x.name = "fuzz";
      x.u.resize(n, nu);
      x.y.resize(n, ny);
      for (Eigen::Index t = 0; t < n; ++t) {
        x.u.row(t).setConstant(0.25 * static_cast<double>(t % 3) - 0.2);
        x.y.row(t).setConstant(0.1 * static_cast<double>(t));
      }
      model->Run(x);
    }
  });
  return 0;
}
