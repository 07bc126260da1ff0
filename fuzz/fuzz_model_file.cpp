// Fuzz target: the model file reader (LoadModel: JSON, orders, channels,
// nonlinearity maps of every family, output limits), then what a loaded model
// is used for: a 2x2 model as the simulator's ModelPlant (a few steps), any
// other as a one-step prediction over a short record. The input is the file.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/sysid/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("model.json", data, size);
  ugv::fuzz::Expect("LoadModel", [&] {
    const ugv::NarxModel model = ugv::LoadModel(path);
    if (model.nu() == 2 && model.ny() == 2) {
      ugv::ModelPlant plant(model);
      for (int k = 0; k < 6; ++k) plant.Step({k < 3 ? 4000.0 : -2500.0, 3000.0});
      plant.Reset();
      plant.Step({1000.0, -1000.0});
    } else if (model.nu() > 0 && model.ny() > 0 && model.nu() <= 64 && model.ny() <= 64) {
      const Eigen::Index n = 8;
      Eigen::MatrixXd u(n, model.nu()), y(n, model.ny());
      for (Eigen::Index t = 0; t < n; ++t) {
        u.row(t).setConstant(0.25 * static_cast<double>(t % 3) - 0.2);
        y.row(t).setConstant(0.1 * static_cast<double>(t));
      }
      model.Predict(u, y);
    }
  });
  return 0;
}
