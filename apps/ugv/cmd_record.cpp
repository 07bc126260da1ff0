// ugv record: run the thesis's recording protocol on the digital twin.

#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/model/twin.h"
#include "ugv/sim/recording.h"
#include "ugv/sysid/manifest.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string out;
  std::string twin;
  std::uint64_t seed = 20240611;
  int samples = RecordingProtocol{}.samples_per_experiment;
  bool force = false;
};

const bool kRegistered = RegisterCommand({
    "record",
    "Record identification experiments (constant PWM and joystick) on the digital twin",
    10,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "Output directory (CSV per experiment + dataset.yaml)")->required();
      app.add_option("--twin", o->twin, "Twin parameter file (default: config/devastator_twin.yaml)");
      app.add_option("--seed", o->seed, "Seed for the protocol and the twin's noise")->capture_default_str();
      app.add_option("--samples", o->samples, "Samples per experiment")->capture_default_str()->check(CLI::Range(10, 1000000));
      app.add_flag("--force", o->force, "Overwrite an existing dataset in --out");
      return [o]() {
        // Where the dataset goes is checked before the protocol runs.
        if (o->out.empty()) throw InputError("--out: the directory name is empty");
        if (!o->force && std::filesystem::exists(o->out + "/dataset.yaml"))
          throw InputError(fmt::format("{}/dataset.yaml: a dataset already exists there (pass --force to overwrite)",
                                       o->out));
        const TwinParams params = LoadTwinParams(o->twin.empty() ? DefaultTwinParamsPath() : o->twin);
        RecordingProtocol protocol;
        protocol.samples_per_experiment = o->samples;
        const auto experiments = RunRecordingProtocol(params, o->seed, protocol);
        WriteRecording(o->out, experiments, params, o->seed, protocol, o->force);
        const RoleSplit data = LoadManifestData(o->out + "/dataset.yaml");
        fmt::print("recorded {} experiments ({} estimation, {} validation) into {}\n", experiments.size(),
                   data.estimation.experiments().size(), data.validation.experiments().size(), o->out);
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
