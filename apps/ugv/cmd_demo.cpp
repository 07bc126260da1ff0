// ugv demo: the end-to-end demonstration on the bundled defaults.

#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "command.h"
#include "ugv/model/twin.h"
#include "ugv/sim/recording.h"
#include "ugv/sysid/manifest.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string out = "out/demo";
  std::string data = std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml";
};

const bool kRegistered = RegisterCommand({
    "demo",
    "End-to-end demo on the bundled defaults",
    1,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "Output directory")->capture_default_str();
      app.add_option("--data", o->data, "Default dataset manifest")->capture_default_str();
      return [o]() {
        fmt::print("== 1. record a short twin experiment into {}/recording\n", o->out);
        RecordingProtocol protocol;
        protocol.samples_per_experiment = 300;
        protocol.constant_estimation = protocol.joystick_estimation = 1;
        protocol.constant_validation = 0;
        protocol.joystick_validation = 1;
        const TwinParams params = LoadTwinParams(DefaultTwinParamsPath());
        const auto recorded = RunRecordingProtocol(params, 1, protocol);
        WriteRecording(o->out + "/recording", recorded, params, 1, protocol, true);
        fmt::print("{}", LoadManifestData(o->out + "/recording/dataset.yaml").estimation.Summary());
        fmt::print("\n== 2. the default dataset {}\n", o->data);
        const RoleSplit data = LoadManifestData(o->data);
        fmt::print("estimation ({} experiments, {} samples):\n{}", data.estimation.experiments().size(),
                   data.estimation.TotalSamples(), data.estimation.Summary());
        fmt::print("validation ({} experiments, {} samples):\n{}", data.validation.experiments().size(),
                   data.validation.TotalSamples(), data.validation.Summary());
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
