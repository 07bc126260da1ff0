// ugv-firmware: the robot's firmware as a host process on the digital twin
// (software in the loop). Argument parsing and wiring only; the runtime is
// ugv::firmware::Firmware, the hardware the host HAL.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "program_cli.h"
#include "ugv/core/error.h"
#include "ugv/firmware/firmware.h"
#include "ugv/firmware/host/twin_hal.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

// SIGINT / SIGTERM / SIGHUP (its terminal closed) stop the firmware cleanly; a closed
// shell socket does not kill it.
void InstallSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGHUP, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

// The command line, with its defaults.
struct Flags {
  std::string udp_local = "127.0.0.1:14556", udp_remote = "127.0.0.1:14550",
              storage = "ugv_storage";
  int shell_port = 5770;
  std::string key_file, twin;
  bool require_signing = false, no_terminal = false, no_truth = false, no_storage = false;
  std::uint64_t seed = 1;
  double link_timeout_s = 0.5;
  double time_scale = 1.0;
};

// Starts the twin and the firmware, and restarts the firmware on a software reset.
int RunFirmware(const Flags& f) {
  namespace fw = ugv::firmware;
  if (!f.no_storage) {
    if (const std::string problem = fw::host::StorageDirProblem(f.storage); !problem.empty()) {
      throw ugv::InputError(fmt::format("--storage '{}': {}", f.storage, problem));
    }
  }
  fw::host::HostHalOptions ho;
  ho.twin_params_path = f.twin;
  ho.seed = f.seed;
  ho.storage_dir = f.no_storage ? std::string() : f.storage;
  ho.udp_local = ugv::io::ParseSocketAddress(f.udp_local, "--udp-local");
  ho.udp_remote = ugv::io::ParseSocketAddress(f.udp_remote, "--udp-remote");
  ho.shell_port = f.shell_port;
  ho.terminal = !f.no_terminal;
  ho.truth = !f.no_truth;
  ho.time_scale = f.time_scale;
  fw::FirmwareOptions fo;
  fo.link_timeout_s = f.link_timeout_s;
  fo.storage_enabled = !f.no_storage;
  if (!f.key_file.empty()) fo.link.key = ugv::io::ReadSigningKeyFile(f.key_file, "--signing-key");
  if (f.require_signing && !fo.link.key) {
    throw ugv::InputError("--require-signing needs --signing-key FILE");
  }
  fo.link.require_signing = f.require_signing;
  fo.external_stop = &g_stop;

  fw::host::HostHal hal(ho);
  // A storage another firmware holds is an error at start, not a storage failure.
  std::string storage_why;
  if (!f.no_storage && !hal.storage().Mount(&storage_why) && hal.storage().in_use_elsewhere())
    throw ugv::InputError(storage_why);
  fo.wheel_radius_m = hal.world().params().geometry.wheel_radius_m;
  InstallSignalHandlers();
  const std::string shell = hal.shell_server()
                                ? fmt::format("shell tcp 127.0.0.1:{}", hal.shell_server()->port())
                                : "shell off";
  const std::string storage_text =
      f.no_storage ? std::string("storage off (--no-storage): not logging, calibration not stored")
                   : "storage " + f.storage;
  std::fprintf(stderr,
               "ugv-firmware: MAVLink on udp %s (local) -> %s (remote), %s, %s, signing %s%s\n",
               f.udp_local.c_str(), f.udp_remote.c_str(), shell.c_str(), storage_text.c_str(),
               fo.link.key ? (f.require_signing ? "required" : "on") : "off",
               f.time_scale == 1.0
                   ? ""
                   : fmt::format(", time x{:g} (faster than real time)", f.time_scale).c_str());
  for (;;) {
    fw::Firmware firmware(hal.hal(), fo);
    const fw::StopReason r = firmware.Run();
    if (r != fw::StopReason::kReset) break;
    std::fprintf(stderr, "ugv-firmware: software reset\n");
  }
  std::fprintf(stderr, "ugv-firmware: stopped\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kProgram = "ugv-firmware";
  CLI::App app{
      "ugv-firmware: Devastator firmware (state machine, commander, shell, logger, "
      "MAVLink v2 over UDP) running on the digital twin"};
  app.set_version_flag("--version", ugv::cli::VersionLine(kProgram), "Print the version and exit");
  Flags f;
  app.add_option("--udp-local", f.udp_local, "HOST:PORT where MAVLink is received")
      ->capture_default_str();
  app.add_option("--udp-remote", f.udp_remote, "HOST:PORT where telemetry is sent")
      ->capture_default_str();
  CLI::Option* storage_opt =
      app.add_option(
             "--storage", f.storage,
             "Storage directory (the SD card); not / nor a system directory such as /etc or /proc")
          ->capture_default_str();
  app.add_flag("--no-storage", f.no_storage,
               "Run without storage: no logging, calibration kept in memory only")
      ->excludes(storage_opt);
  app.add_option("--shell-port", f.shell_port,
                 "Loopback TCP port of the shell (0: any free port, -1: none)")
      ->capture_default_str()
      ->check(ugv::cli::IntegerRange(-1, 65535));
  app.add_option("--signing-key", f.key_file,
                 "File with the 32-byte signing secret as 64 hex characters");
  app.add_flag("--require-signing", f.require_signing,
               "Drop unsigned or badly signed frames without an answer (needs --signing-key)");
  app.add_option("--twin", f.twin, "Twin parameter file (default: config/devastator_twin.yaml)");
  app.add_option("--seed", f.seed, "Seed of the twin's sensor noise")
      ->capture_default_str()
      ->check(ugv::cli::IntegerRange(0, std::numeric_limits<std::uint64_t>::max()));
  app.add_option("--link-timeout", f.link_timeout_s, "Link-loss failsafe timeout T [s]")
      ->capture_default_str()
      ->check(ugv::cli::FiniteRange(0.05, 60.0, "s"));
  app.add_option(
         "--time-scale", f.time_scale,
         "Run the twin and the firmware's clock K times faster than real time (recordings and "
         "tests "
         "in simulation; every period and timeout, --link-timeout too, is in the firmware's time)")
      ->capture_default_str()
      ->check(ugv::cli::FiniteRange(1.0, 64.0, ""));
  app.add_flag("--no-terminal", f.no_terminal, "No shell on stdin/stdout (the TCP shell stays)");
  app.add_flag("--no-truth", f.no_truth, "Do not publish the twin's ground truth (UGV_TRUTH)");
  if (const auto exit_code = ugv::cli::ParseCommandLine(app, argc, argv, kProgram))
    return *exit_code;

  try {
    return RunFirmware(f);
  } catch (const ugv::InputError& e) {
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  } catch (const std::exception& e) {
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  }
}
