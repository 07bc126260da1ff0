// ugv generate positioning: the positioning benchmark's dataset
// (src/ugv/sim/positioning.h): estimation by multisines, validation by pulses,
// steps and a slow triangle.

#include <fmt/format.h>

#include <memory>

#include "command.h"
#include "ugv/sim/positioning.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string out;
  PositioningOptions positioning;
  bool force = false;
};

void AddPositioningFlags(CLI::App& sub, Options& o) {
  PositioningOptions& p = o.positioning;
  sub.add_option("--out", o.out, "Dataset directory to write (CSV files + dataset.yaml)")
      ->required();
  sub.add_option("--seed", p.seed, "Seed of the multisine phases and the sensor noise")
      ->capture_default_str();
  sub.add_option("--estimation-experiments", p.estimation_experiments,
                 "Multisine experiments (estimation)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  sub.add_option("--estimation-samples", p.estimation_samples, "Samples per estimation experiment")
      ->capture_default_str()
      ->check(CLI::Range(100, 10000000));
  sub.add_option("--validation-samples", p.validation_samples,
                 "Samples per validation experiment (pulses, steps, triangle)")
      ->capture_default_str()
      ->check(CLI::Range(100, 10000000));
  sub.add_option("--amplitude", p.amplitude_v, "Peak voltage of every input [V]")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1e3));
  sub.add_option("--noise", p.plant.noise_rad, "Position sensor noise before quantisation [rad]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  sub.add_flag("--force", o.force, "Overwrite an existing dataset in --out");
}

const bool kRegistered = RegisterCommand({
    "generate",
    "Generate a benchmark dataset: positioning (a motor and load with friction, a quantised "
    "position sensor)",
    17,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.require_subcommand(1);
      CLI::App* positioning = app.add_subcommand(
          "positioning",
          "DC motor + load with viscous, Coulomb and Stribeck friction, 4096-count encoder with "
          "noise; estimation by multisines, validation by pulses, steps and a slow triangle");
      AddPositioningFlags(*positioning, *o);
      return [o]() {
        WritePositioningDataset(o->out, o->positioning, o->force);
        fmt::print("positioning benchmark written to {}/dataset.yaml (seed {})\n", o->out,
                   o->positioning.seed);
        return 0;
      };
    },
});

}  // namespace
}  // namespace ugv::cli
