// ugv record: run the thesis's recording protocol on the digital twin, or through
// a running firmware (--firmware: record_firmware.h).

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <memory>

#include "command.h"
#include "interrupt.h"
#include "output_paths.h"
#include "record_firmware.h"
#include "ugv/core/error.h"
#include "ugv/io/signing_key.h"
#include "ugv/model/twin.h"
#include "ugv/sim/recording.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/teleop/pad_link.h"

namespace ugv::cli {
namespace {

struct Options {
  std::string out;
  std::string twin;
  std::uint64_t seed = 20240611;
  int samples = RecordingProtocol{}.samples_per_experiment;
  std::string experiments;  ///< "CE,CV,JE,JV"
  double max_pwm_us = 20000.0;
  bool force = false;
  // Through a firmware.
  bool firmware = false;
  std::string udp_local = "127.0.0.1:14550", udp_remote = "127.0.0.1:14556", key_file;
  double connect_timeout_s = 10.0;
  // Human-driven experiments in place of the joystick ones (--gamepad).
  bool gamepad = false;
  ::ugv::teleop::PadOptions pad;
};

RecordingProtocol Protocol(const Options& o) {
  RecordingProtocol p = ProtocolFromFlags(o.samples, o.experiments);
  p.max_pwm_us = o.max_pwm_us;
  return p;
}

std::string FirmwareProvenance(const Options& o, const RecordingProtocol& protocol,
                               const FirmwareRecordingOptions& fo, const FirmwareRecording& r,
                               const ::ugv::teleop::PadLink* pad) {
  std::string gamepad;
  if (pad)
    gamepad = fmt::format("  gamepad: {}\n  gamepad_events: {}\n", YamlQuoted(pad->device_name()),
                          YamlQuoted(o.pad.events_file));
  return fmt::format(
             "protocol:\n  generator: ugv record --firmware\n  seed: {}\n  samples_per_experiment: "
             "{}\n"
             "  constant_estimation: {}\n  constant_validation: {}\n  joystick_estimation: {}\n  "
             "joystick_validation: {}\n"
             "  firmware: {}\n  signed: {}\n  complete: {}\n  max_command_lag_s: {:.4f}\n  "
             "late_slots: "
             "{}\n"
             "  max_slot_delay_s: {:.4f}\n  repeated_experiments: {}\n",
             o.seed, protocol.samples_per_experiment, protocol.constant_estimation,
             protocol.constant_validation, protocol.joystick_estimation,
             protocol.joystick_validation, YamlQuoted(o.udp_remote), fo.link.key ? "true" : "false",
             r.complete ? "true" : "false", r.max_command_lag_s, r.late_slots, r.max_slot_delay_s,
             r.repeated) +
         gamepad;
}

// Where the experiments of an incomplete recording went, for its stderr line.
std::string KeptNote(const FirmwareRecording& r, const std::string& written,
                     const OutputTarget& target) {
  const std::string kept = target.existed() ? fmt::format("--out {} is kept", target.path()) : "";
  if (r.experiments.empty()) return kept.empty() ? "" : " (" + kept + ")";
  if (written == target.path()) return " (the complete experiments are written)";
  return fmt::format(" (the complete experiments are written to {}; {})", written, kept);
}

int RecordFirmware(const Options& o, const RecordingProtocol& protocol, OutputTarget& target) {
  FirmwareRecordingOptions fo;
  fo.udp_local = o.udp_local;
  fo.udp_remote = o.udp_remote;
  fo.link.sysid = 255;   // a ground station
  fo.link.compid = 190;  // MAV_COMP_ID_MISSIONPLANNER
  if (!o.key_file.empty()) fo.link.key = io::ReadSigningKeyFile(o.key_file, "--signing-key");
  fo.wheel_radius_m =
      LoadTwinParams(o.twin.empty() ? DefaultTwinParamsPath() : o.twin).geometry.wheel_radius_m;
  fo.connect_timeout_s = o.connect_timeout_s;
  fo.stop = InterruptScope::flag();
  std::vector<PlannedExperiment> plan = PlanRecording(o.seed, protocol);
  std::unique_ptr<::ugv::teleop::PadLink> pad;
  if (o.gamepad) {
    pad = std::make_unique<::ugv::teleop::PadLink>(
        o.pad, [](const std::string& n) { fmt::print(stderr, "ugv record: {}\n", n); });
    if (!pad->present())
      throw InputError("--gamepad: no gamepad to record with (plug one in, or give DEVICE)");
    plan = WithGamepadExperiments(std::move(plan));
    if (std::none_of(plan.begin(), plan.end(),
                     [](const PlannedExperiment& e) { return e.kind == "gamepad"; }))
      throw InputError(fmt::format(
          "--gamepad: --experiments {} plans no joystick experiment for the gamepad to drive",
          o.experiments));
    fo.gamepad = GamepadSlots(*pad);
  }
  const FirmwareRecording r = RecordThroughFirmware(plan, protocol.sample_time_s, fo);
  // An incomplete recording never replaces an existing dataset: it goes beside it.
  const std::string written = r.complete ? o.out : target.Partial();
  if (!r.experiments.empty())
    WriteFirmwareDataset(written, r.experiments, protocol.sample_time_s,
                         FirmwareProvenance(o, protocol, fo, r, pad.get()),
                         o.force || written != o.out);
  fmt::print(
      "recorded {} of {} experiments through the firmware into {} (worst command lag {:.1f} ms, {} "
      "late "
      "slots, {} experiments recorded again)\n",
      r.experiments.size(), plan.size(), r.experiments.empty() ? std::string("nothing") : written,
      1e3 * r.max_command_lag_s, r.late_slots, r.repeated);
  if (r.complete) return kExitOk;
  fmt::print(stderr, "ugv record: stopped: {}{}\n", r.stopped_by, KeptNote(r, written, target));
  return InterruptScope::requested() ? InterruptScope::exit_code() : kExitError;
}

// On the twin: nothing is written when interrupted (the recording is quick to repeat).
int RecordTwin(const Options& o, const RecordingProtocol& protocol) {
  const TwinParams params = LoadTwinParams(o.twin.empty() ? DefaultTwinParamsPath() : o.twin);
  const auto experiments = RunRecordingProtocol(params, o.seed, protocol, InterruptScope::flag());
  if (InterruptScope::requested()) {
    fmt::print(stderr, "ugv record: interrupted: nothing written{}\n",
               std::filesystem::exists(o.out) ? fmt::format(" (--out {} is kept)", o.out) : "");
    return InterruptScope::exit_code();
  }
  WriteRecording(o.out, experiments, params, o.seed, protocol, o.force);
  const RoleSplit data = LoadManifestData(o.out + "/dataset.yaml");
  fmt::print("recorded {} experiments ({} estimation, {} validation) into {}\n", experiments.size(),
             data.estimation.experiments().size(), data.validation.experiments().size(), o.out);
  if (!InterruptScope::requested()) return kExitOk;
  fmt::print(stderr, "ugv record: interrupted after the dataset was complete: it is in {}\n",
             o.out);
  return InterruptScope::exit_code();
}

// Where the dataset goes is checked before the protocol runs.
void CheckOut(const Options& o) {
  if (o.out.empty()) throw InputError("--out: the directory name is empty");
  CommandPaths()
      .Input("--twin", o.twin)
      .Input("--signing-key", o.key_file)
      .Input("--gamepad-map", o.pad.map_file)
      .Input("--gamepad-events", o.pad.events_file)
      .Output("--out", o.out, OutputKind::kReplacedDirectory)
      .Check();
  CheckDatasetDir(o.out, o.force, "pass --force to overwrite");
  // A recording through the firmware that stops midway may go beside --out.
  if (o.firmware && OutputTarget(o.out).existed())
    CheckDatasetDir(PartialOutputPath(o.out), true, "");
}

const bool kRegistered = RegisterCommand({
    "record",
    "Record identification experiments (constant PWM and joystick) on the digital twin",
    10,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "Output directory (CSV per experiment + dataset.yaml)")
          ->required();
      app.add_option("--twin", o->twin,
                     "Twin parameter file (default: config/devastator_twin.yaml)");
      app.add_option("--seed", o->seed, "Seed for the protocol and the twin's noise")
          ->capture_default_str();
      app.add_option("--samples", o->samples, "Samples per experiment")
          ->capture_default_str()
          ->check(CLI::Range(10, 1000000));
      app.add_option(
          "--experiments", o->experiments,
          "Counts CE,CV,JE,JV: constant-PWM and joystick experiments for estimation and validation "
          "(default 4,1,4,2)");
      app.add_option("--max-pwm", o->max_pwm_us,
                     "Scale every command into |PWM| <= this (us): the protocol at low PWM")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 20000.0));
      app.add_flag("--force", o->force, "Overwrite an existing dataset in --out");
      app.add_flag(
          "--firmware", o->firmware,
          "Record through a running firmware over MAVLink (real time) instead of the twin");
      app.add_option("--udp-local", o->udp_local,
                     "With --firmware: HOST:PORT where the telemetry arrives")
          ->capture_default_str();
      app.add_option("--udp-remote", o->udp_remote,
                     "With --firmware: HOST:PORT of the firmware (its --udp-local)")
          ->capture_default_str();
      app.add_option("--signing-key", o->key_file,
                     "With --firmware: file with the 32-byte signing secret (64 hex)");
      app.add_option("--connect-timeout", o->connect_timeout_s,
                     "With --firmware: seconds to wait for its HEARTBEAT")
          ->capture_default_str()
          ->check(CLI::Range(0.1, 3600.0));
      CLI::Option* gamepad =
          app.add_option("--gamepad", o->pad.device,
                         "With --firmware: the joystick experiments are driven by a person on a "
                         "gamepad (DEVICE, or the first one found), kind 'gamepad'")
              ->expected(0, 1);
      app.add_option("--gamepad-map", o->pad.map_file,
                     "With --gamepad: mapping YAML (default: the bundled one for the device)");
      app.add_option("--gamepad-events", o->pad.events_file,
                     "With --firmware: replay an evemu-record file as the gamepad (implies "
                     "--gamepad)");
      app.footer(
          "With --firmware the protocol runs in real time (samples x Ts per experiment, plus a "
          "stop between\n"
          "experiments): arm, SYS_RUN_AUTO, PWM commands at Ts, wheel speeds from WHEEL_DISTANCE "
          "on the\n"
          "firmware's clock; Ctrl-C stops, leaves the firmware safe and disarmed and keeps the "
          "complete\n"
          "experiments (in DIR.partial when --out already holds a dataset, which is kept). The "
          "seed\n"
          "selects the same commands as on the twin. --out is written whole: aside, then swapped "
          "in.\n"
          "--gamepad: each joystick experiment (the JE, JV counts) is driven by a person instead, "
          "for the\n"
          "same --samples at Ts; the stick is mixed as in `ugv teleop --gamepad`, the stop "
          "button ends the\n"
          "recording; it is named gamepad_NN, of kind 'gamepad' in dataset.yaml.");
      return [o, gamepad]() {
        o->gamepad = gamepad->count() > 0 || !o->pad.events_file.empty();
        if (o->gamepad && !o->firmware)
          throw InputError(
              "--gamepad: human-driven experiments are recorded through the "
              "firmware: add --firmware");
        InterruptScope interrupt;
        CheckOut(*o);
        OutputTarget target(o->out);
        const RecordingProtocol protocol = Protocol(*o);
        return o->firmware ? RecordFirmware(*o, protocol, target) : RecordTwin(*o, protocol);
      };
    },
});

}  // namespace
}  // namespace ugv::cli
