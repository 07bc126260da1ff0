// ugv import: identification datasets from what a robot logged (docs/data.md,
// "From the firmware's logs", "From a rosbag").
//
//   ugv import firmware-logs STORAGE_DIR --out DIR   the firmware's sensor and actuation logs
//   ugv import rosbag BAG --out DIR                   a ROS 1 bag (when built with ROS's bag
//   library)

#include <fmt/format.h>

#include <filesystem>
#include <memory>

#include "command.h"
#include "output_paths.h"
#include "ugv/core/error.h"
#include "ugv/model/twin.h"
#include "ugv/rosbag/bag_import.h"  // plain C++ (no ROS); only its functions need the library
#include "ugv/sysid/data/firmware_logs.h"

namespace ugv::cli {
namespace {

// What every import shares: the output, the resampling and split, the roles.
struct ImportOptions {
  std::string source;  ///< STORAGE_DIR or BAG
  std::string out;
  FirmwareLogImportOptions import;
  std::vector<std::string> roles;  ///< NAME=estimation|validation
  bool force = false;
  // rosbag only (its `import` and `geometry` are filled from the options above and --twin)
  RosbagImportOptions bag;
  std::string stamps = "bag";
  std::string twin;
};

ExperimentRole ParseRole(const std::string& text, const std::string& entry) {
  if (text == "estimation") return ExperimentRole::kEstimation;
  if (text == "validation") return ExperimentRole::kValidation;
  throw InputError(fmt::format("--role {}: '{}' is not estimation or validation", entry, text));
}

// Checks what can be checked before reading: --out (not an input, a place for a dataset), --role.
void Prepare(ImportOptions& o, const std::string& source_name) {
  if (o.out.empty()) throw InputError("--out: the directory name is empty");
  CommandPaths()
      .Input(source_name, o.source)
      .Input("--twin", o.twin)
      .Output("--out", o.out, OutputKind::kReplacedDirectory)
      .Check();
  CheckDatasetDir(o.out, o.force, "pass --force to overwrite");
  for (const std::string& entry : o.roles) {
    const std::size_t eq = entry.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(
          fmt::format("--role {}: expected NAME=estimation or NAME=validation", entry));
    o.import.roles[entry.substr(0, eq)] = ParseRole(entry.substr(eq + 1), entry);
  }
}

void PrintImport(const FirmwareLogImport& r, const ImportOptions& o, const std::string& what) {
  for (const std::string& note : r.notes) fmt::print(stderr, "ugv import: note: {}\n", note);
  int validation = 0;
  double seconds = 0.0;
  for (const FirmwareExperiment& e : r.experiments) {
    validation += e.role == ExperimentRole::kValidation;
    seconds += static_cast<double>(e.time_s.size()) * o.import.sample_time_s;
  }
  fmt::print("imported {} experiment{} ({} estimation, {} validation, {:.1f} s) from {} into {}\n",
             r.experiments.size(), r.experiments.size() == 1 ? "" : "s",
             r.experiments.size() - static_cast<std::size_t>(validation), validation, seconds, what,
             o.out);
  for (const FirmwareExperiment& e : r.experiments) {
    fmt::print("  {:<10} {:<10} {:6.1f} s from {} time {:.3f} s\n", e.name,
               e.role == ExperimentRole::kValidation ? "validation" : "estimation",
               static_cast<double>(e.time_s.size()) * o.import.sample_time_s,
               what == "the bag" ? "bag" : "firmware", e.firmware_time_s.front());
  }
}

int RunFirmwareLogs(ImportOptions o) {
  Prepare(o, "STORAGE_DIR");
  const FirmwareLogImport r = ImportFirmwareLogs(o.source, o.import);
  WriteImportedDataset(o.out, r, o.import, std::filesystem::absolute(o.source).string(), o.force);
  PrintImport(r, o, fmt::format("{} log files", r.files.size()));
  return 0;
}

int RunRosbag(ImportOptions o) {
#if UGV_HAVE_ROSBAG
  Prepare(o, "BAG");
  RosbagImportOptions ro = o.bag;
  ro.import = o.import;
  ro.header_stamps = o.stamps == "header";
  ro.geometry = LoadTwinParams(o.twin.empty() ? DefaultTwinParamsPath() : o.twin).geometry;
  const FirmwareLogImport r = ImportRosbag(o.source, ro);
  WriteRosbagDataset(o.out, r, ro, o.source, o.force);
  PrintImport(r, o, "the bag");
  return 0;
#else
  (void)o;
  throw InputError(
      "this ugv was built without the ROS 1 bag library: install librosbag-storage-dev, "
      "libsensor-msgs-dev "
      "and libnav-msgs-dev (scripts/install-deps.sh does) and rebuild");
#endif
}

// The options both imports take.
void AddCommonOptions(CLI::App* app, ImportOptions& o, double default_max_gap_s) {
  o.import.max_gap_s = default_max_gap_s;
  app->add_option("--out", o.out, "Output directory (CSV per experiment + dataset.yaml)")
      ->required();
  app->add_option("--ts", o.import.sample_time_s, "Sample time of the dataset [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 10.0));
  app->add_option("--max-gap", o.import.max_gap_s,
                  "A gap in a log longer than this ends an experiment [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 3600.0));
  app->add_option("--min-duration", o.import.min_duration_s,
                  "Shorter driven stretches are left out [s]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  app->add_option("--validation-every", o.import.validation_every,
                  "Every Nth experiment is for validation (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  app->add_option("--role", o.roles,
                  "NAME=estimation|validation: the role of one experiment (repeatable)");
  app->add_flag("--force", o.force, "Overwrite an existing dataset in --out");
}

const bool kRegistered = RegisterCommand({
    "import",
    "Make an identification dataset from a robot's logs (the firmware's storage, a rosbag)",
    15,
    [](CLI::App& app) -> RunFn {
      app.require_subcommand(1, 1);
      auto fw = std::make_shared<ImportOptions>();
      CLI::App* logs = app.add_subcommand("firmware-logs",
                                          "The firmware's sensors_NNNN.csv and actuation_NNNN.csv "
                                          "(its storage directory, e.g. the SD card)");
      logs->add_option("STORAGE_DIR", fw->source, "The firmware's storage directory")->required();
      AddCommonOptions(logs, *fw, 0.25);
      logs->footer(
          "An experiment is a stretch in which the robot was armed in SYS_RUN_AUTO or "
          "SYS_RUN_MANUAL;\n"
          "a mode change, a disarm, a gap or a firmware restart ends it. Row k holds the PWM "
          "applied\n"
          "from t_k on and the mean wheel speeds measured over (t_k - Ts, t_k], as `ugv record` "
          "writes.");

      auto bag = std::make_shared<ImportOptions>();
      CLI::App* rb =
          app.add_subcommand("rosbag", "A ROS 1 bag of the motor commands and the wheel speeds");
      rb->add_option("BAG", bag->source, "The bag file")->required();
      AddCommonOptions(rb, *bag, 0.5);
      rb->add_option("--pwm-topic", bag->bag.pwm_topic,
                     "Motor commands (PWM_cmd: PWM_left, PWM_right [us])")
          ->capture_default_str();
      rb->add_option(
            "--wheel-topic", bag->bag.wheel_topic,
            "Wheel speeds (sensor_msgs/JointState [rad/s] or nav_msgs/Odometry of the tracks)")
          ->capture_default_str();
      rb->add_option("--state-topic", bag->bag.state_topic,
                     "Firmware state (std_msgs/UInt32), when recorded")
          ->capture_default_str();
      rb->add_option("--armed-topic", bag->bag.armed_topic,
                     "Firmware armed flag (std_msgs/Bool), when recorded")
          ->capture_default_str();
      rb->add_option("--stamps", bag->stamps,
                     "Times from the bag (receive time) or the message headers")
          ->capture_default_str()
          ->check(CLI::IsMember({"bag", "header"}));
      rb->add_option("--twin", bag->twin,
                     "Twin parameter file whose sprocket radius and track width turn Odometry into "
                     "wheel speeds "
                     "(default: config/devastator_twin.yaml)");
      rb->footer(
          "With the firmware's state and armed topics in the bag, an experiment is a stretch armed "
          "in\n"
          "SYS_RUN_AUTO or SYS_RUN_MANUAL; without them every stretch of commands is one. A gap "
          "longer\n"
          "than --max-gap ends it. Rows as for firmware-logs.");
      return [fw, logs, bag, rb]() {
        if (logs->parsed()) return RunFirmwareLogs(*fw);
        if (rb->parsed()) return RunRosbag(*bag);
        throw InputError("name what to import: firmware-logs or rosbag");
      };
    },
});

}  // namespace
}  // namespace ugv::cli
