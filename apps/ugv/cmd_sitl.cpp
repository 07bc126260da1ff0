// ugv sitl: the deployed stack in software-in-the-loop. Starts ugv-firmware
// (on the digital twin) and ugv-companion (EKF + APF + controller) as separate
// processes talking MAVLink v2 over loopback UDP, runs a mission, stops both
// whatever happens, and reports the mission metrics, the EKF's error against
// the twin's ground truth, and plots beside the simulation on a plant model
// (--plant, by default the bundled NARX).

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "command.h"
#include "interrupt.h"
#include "process.h"
#include "serial_bridge.h"
#include "sim_options.h"
#include "sim_report.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/io/udp_socket.h"
#include "ugv/mavlink/link.h"
#include "ugv/mavlink/system_mode.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/simulator.h"

namespace ugv::cli {
namespace {

namespace fs = std::filesystem;
namespace mav = ugv::mavlink;

struct Options {
  MissionFlags sim = [] {
    MissionFlags f;
    f.mission = "real";
    return f;
  }();
  std::string out = "out/sitl";
  double kill_companion_after_s = 0.0;
  bool json = false;
  bool no_plots = false;
  std::string firmware = "host";  ///< host: ugv-firmware; qemu: the Cortex-M4F image in QEMU
  std::string firmware_image;     ///< qemu: the image (default: the build's mcu/ugv_fw_mps2.elf)
  int qemu_icount = -1;           ///< qemu: -icount shift=N (-1: off, the host's clock)
  std::optional<int> qemu_nice;   ///< qemu: its niceness (unset: kQemuNice; 0: the caller's)
  double time_scale = 1.0;        ///< host: the firmware and the companion K times real time
};

constexpr int kQemuNice = -10;  ///< QEMU's default niceness (docs/sitl.md)

// After the companion is killed, listens where it listened and reports when
// the firmware shows its link-loss failsafe (mode) and zero PWM (servo outputs).
nlohmann::json WatchFailsafe(int port, double window_s) {
  io::UdpSocket sock({"127.0.0.1", port}, {"127.0.0.1", 9});
  mav::Link link(mav::LinkConfig{});
  const auto t0 = std::chrono::steady_clock::now();
  double failsafe_at = -1.0, stopped_at = -1.0;
  std::string status;
  mav::StatustextAssembler texts;
  std::array<std::uint8_t, 2048> buf{};
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < window_s &&
         (failsafe_at < 0 || stopped_at < 0)) {
    const long n = sock.Receive(buf, 50);
    if (n <= 0) continue;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    link.Receive(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), 0,
                 [&](const mav::FrameView& f, const mav::Message& m) {
                   if (const auto* hb = std::get_if<mav::Heartbeat>(&m)) {
                     if (hb->custom_mode == mav::ToCustomMode(mav::SystemMode::kFailsafeLink) &&
                         failsafe_at < 0)
                       failsafe_at = t;
                   } else if (const auto* so = std::get_if<mav::ServoOutputRaw>(&m)) {
                     if (so->servo_raw[0] == 20000 && so->servo_raw[1] == 20000 && stopped_at < 0)
                       stopped_at = t;
                   } else if (const auto* st = std::get_if<mav::Statustext>(&m)) {
                     for (auto& text : texts.Add(f.sysid, f.compid, *st)) {
                       if (status.empty()) status = std::move(text.text);
                     }
                   }
                 });
  }
  nlohmann::json j;
  j["failsafe_state_seen"] = failsafe_at >= 0;
  j["motors_stopped"] = stopped_at >= 0;
  j["failsafe_seen_after_kill_s"] =
      failsafe_at >= 0 ? nlohmann::json(failsafe_at) : nlohmann::json(nullptr);
  j["motors_stopped_after_kill_s"] =
      stopped_at >= 0 ? nlohmann::json(stopped_at) : nlohmann::json(nullptr);
  j["statustext"] = status;
  return j;
}

// With a planner: the companion's plan from the start and the samples where a recovery
// ran (at the twin's true pose), coloured by kind.
std::string PlannerTerms(const std::string& dir, const nlohmann::json& result) {
  std::string terms;
  if (fs::exists(dir + "/companion_path.csv"))
    terms +=
        ", 'companion_path.csv' using 'x_m':'y_m' with lines lw 1 dt 3 lc rgb '#9467bd' title "
        "'planned path (companion)'";
  int recoveries = 0;
  if (result.contains("recoveries"))
    for (const auto& it : result["recoveries"].items()) recoveries += it.value().get<int>();
  if (recoveries > 0)
    terms +=
        ", 'companion.csv' using 'truth_x_m':(column('recovery') > 0 ? column('truth_y_m') : "
        "NaN):'recovery' with points pt 7 ps 0.6 lc variable title 'recovery (1 replan, 2 spin, "
        "3 back-up, 4 wait)'";
  return terms;
}

void PlotSitl(const std::string& dir, const Mission& mission, const std::string& sim_csv,
              const nlohmann::json& result) {
  const std::string script = fmt::format(
      "{}set output 'sitl_trajectory.png'\nset size ratio -1\nset xlabel 'x [m]'\nset ylabel 'y "
      "[m]'\n"
      "set title 'mission {}: twin truth vs EKF (SITL) vs simulation'\nset key outside bottom "
      "center horizontal\n"
      "plot {}, 'companion.csv' using 'truth_x_m':'truth_y_m' with lines lw 2 lc rgb '#1f77b4' "
      "title 'SITL truth (twin)', "
      "'companion.csv' using 'ekf_x_m':'ekf_y_m' with lines lw 2 dt 2 lc rgb '#ff7f0e' title 'SITL "
      "EKF estimate', "
      "'{}' using 'x_m':'y_m' with lines lw 2 lc rgb '#2ca02c' title 'simulation (--plant)'{}\n"
      "set output 'sitl_ekf_error.png'\nset size noratio\nset xlabel 't [s]'\nset ylabel 'error "
      "[m], [rad]'\n"
      "set title 'EKF error against the twin truth, with 1-sigma'\nset key inside top left\n"
      "plot 'companion.csv' using 't_s':(sqrt(($2-$10)**2+($3-$11)**2)) with lines lw 2 title "
      "'position error', "
      "'companion.csv' using 't_s':(sqrt($7**2+$8**2)) with lines dt 2 title 'position 1-sigma', "
      "'companion.csv' using 't_s':(abs($4-$12)) with lines lw 2 title '|heading error|', "
      "'companion.csv' using 't_s':'ekf_sigma_psi_rad' with lines dt 2 title 'heading 1-sigma'\n"
      "set output 'sitl_pwm.png'\nset ylabel 'PWM [us]'\nset title 'PWM commands sent to the "
      "firmware'\n"
      "plot 'companion.csv' using 't_s':'pwm_left_us' with steps title 'PWM left', "
      "'companion.csv' using 't_s':'pwm_right_us' with steps title 'PWM right'\n",
      PlotHeader(), mission.name, WriteScene(dir, mission, "sitl"),
      fs::path(sim_csv).filename().string(), PlannerTerms(dir, result));
  RunGnuplot(dir, "sitl.gp", script);
}

// The firmware's command line: ugv-firmware, or (--firmware qemu) QEMU with the image, whose
// UART0 the bridge then reaches on *serial_port (0: no bridge).
std::vector<std::string> FirmwareArgs(const Options& o, const std::string& bin,
                                      const std::string& dir, int fw_port, int comp_port,
                                      int* serial_port_out) {
  std::vector<std::string> fw_args = {bin + "/ugv-firmware",
                                      "--udp-local",
                                      fmt::format("127.0.0.1:{}", fw_port),
                                      "--udp-remote",
                                      fmt::format("127.0.0.1:{}", comp_port),
                                      "--storage",
                                      dir + "/storage",
                                      "--shell-port",
                                      "0",
                                      "--no-terminal",
                                      "--seed",
                                      std::to_string(o.sim.seed)};
  if (o.time_scale != 1.0) {
    // Every period and timeout of the firmware is in its own (faster) time: its link
    // timeout is scaled so that it stays 0.5 s of wall time, as the companion's keep-alive
    // and heartbeats are.
    fw_args.insert(fw_args.end(), {"--time-scale", fmt::format("{}", o.time_scale),
                                   "--link-timeout", fmt::format("{}", 0.5 * o.time_scale)});
  }
  int& serial_port = *serial_port_out;
  serial_port = 0;
  if (o.firmware == "qemu" && o.time_scale != 1.0)
    RaiseInputError("--time-scale needs --firmware host (the emulated board runs in real time)");
  if (o.firmware != "qemu" && (o.qemu_icount >= 0 || !o.firmware_image.empty() || o.qemu_nice))
    RaiseInputError(o.qemu_icount >= 0          ? "--qemu-icount needs --firmware qemu"
                    : !o.firmware_image.empty() ? "--firmware-image needs --firmware qemu"
                                                : "--qemu-nice needs --firmware qemu");
  if (o.firmware == "qemu") {
    // The emulated Cortex-M4 board: the image's UART0 is a TCP server the bridge
    // connects to; without --qemu-icount the guest runs on the host's real-time clock.
    const std::string image =
        o.firmware_image.empty() ? bin + "/../mcu/ugv_fw_mps2.elf" : o.firmware_image;
    if (!fs::exists(image)) {
      RaiseInputError(
          fmt::format("firmware image '{}' not found (build it with scripts/build-mcu.sh)", image));
    }
    std::string qemu;
    for (std::string_view path = std::getenv("PATH") ? std::getenv("PATH") : "/usr/bin";
         qemu.empty();) {
      const std::size_t colon = path.find(':');
      const std::string candidate = std::string(path.substr(0, colon)) + "/qemu-system-arm";
      if (::access(candidate.c_str(), X_OK) == 0) qemu = candidate;
      if (colon == std::string_view::npos) break;
      path.remove_prefix(colon + 1);
    }
    if (qemu.empty())
      RaiseInputError("qemu-system-arm not found on PATH (scripts/install-deps.sh installs it)");
    serial_port = io::FreeUdpPort();
    // The board has a processor of its own; on the host the emulator shares the cores
    // with everything else, and its UART hands over one byte per guest interrupt, so a
    // busy machine delays every byte of the companion's frames (docs/sitl.md). QEMU
    // therefore runs at a raised priority (nice -10) where permitted (root or
    // CAP_SYS_NICE; otherwise nice(1) notes it in firmware.log and runs it unchanged).
    fw_args.clear();
    const int nice = o.qemu_nice.value_or(kQemuNice);
    if (nice != 0 && ::access("/usr/bin/nice", X_OK) == 0)
      fw_args = {"/usr/bin/nice", "-n", std::to_string(nice)};
    const std::vector<std::string> qemu_args = {
        qemu,
        "-M",
        "mps2-an386",
        "-kernel",
        image,
        "-nographic",
        "-monitor",
        "none",
        "-semihosting-config",
        "enable=on,target=native",
        "-serial",
        fmt::format("tcp:127.0.0.1:{},server=on,wait=off", serial_port)};
    fw_args.insert(fw_args.end(), qemu_args.begin(), qemu_args.end());
    if (o.qemu_icount >= 0) {
      // The guest's clock counts instructions (2^N ns each), so the image's step times are
      // instruction counts; idle time still passes in real time (sleep=on).
      fw_args.push_back("-icount");
      fw_args.push_back(fmt::format("shift={},sleep=on", o.qemu_icount));
    }
  }
  return fw_args;
}

// The text report of a run (j: sitl.json).
void PrintSitl(const Options& o, const Mission& mission, const std::string& controller,
               const nlohmann::json& j, const nlohmann::json& failsafe, bool killed,
               const SimResult& sim) {
  auto num = [&](const nlohmann::json& v, const char* key) {
    return v.contains(key) && v[key].is_number() ? fmt::format("{:.3f}", v[key].get<double>())
                                                 : std::string("-");
  };
  fmt::print("SITL mission '{}' with {}: {}{}\n", mission.name, controller,
             j.value("termination", "?"), j.value("success", false) ? " (success)" : "");
  if (killed) {
    fmt::print(
        "  companion killed after {:.1f} s; firmware failsafe state seen: {}, motors stopped: {} "
        "({} s)\n",
        o.kill_companion_after_s, failsafe["failsafe_state_seen"].get<bool>(),
        failsafe["motors_stopped"].get<bool>(), num(failsafe, "motors_stopped_after_kill_s"));
  } else {
    fmt::print("  {:<28} {:>10} {:>14}\n", "", "SITL (twin)", "simulation");
    for (const char* k : {"time_to_goal_s", "path_length_m", "max_abs_cross_track_m",
                          "rms_cross_track_m", "final_distance_m", "saturation_fraction"})
      fmt::print("  {:<28} {:>10} {:>14}\n", k, num(j, k), num(j["simulation"], k));
    fmt::print("  {:<28} {:>10}\n  {:<28} {:>10}\n", "ekf_rms_position_error_m",
               num(j, "ekf_rms_position_error_m"), "ekf_max_position_error_m",
               num(j, "ekf_max_position_error_m"));
    fmt::print("  simulation plant: {}\n", sim.plant_description);
    if (j.contains("planner")) {
      const nlohmann::json& r = j["recoveries"];
      fmt::print("  planner {}: {} plan(s); recoveries: replan {}, spin {}, back-up {}, wait {}\n",
                 j["planner"].get<std::string>(), j.value("plans", 0), r.value("replan", 0),
                 r.value("spin", 0), r.value("back-up", 0), r.value("wait", 0));
    }
    if (j.contains("stop_reason") && j["stop_reason"].is_object())
      fmt::print("  stopped: {}\n", j["stop_reason"].value("text", std::string()));
  }
}

// The companion's command line: the mission, the controller and --settings as given.
std::vector<std::string> CompanionArgs(const Options& o, const std::string& bin,
                                       const std::string& dir, const std::string& mission,
                                       const std::string& controller, int fw_port, int comp_port) {
  std::vector<std::string> companion_args = {bin + "/ugv-companion",
                                             "--mission",
                                             mission,
                                             "--controller",
                                             controller,
                                             "--udp-local",
                                             fmt::format("127.0.0.1:{}", comp_port),
                                             "--udp-remote",
                                             fmt::format("127.0.0.1:{}", fw_port),
                                             "--out",
                                             dir};
  if (!o.sim.settings.empty()) {
    companion_args.push_back("--settings");
    companion_args.push_back(fs::absolute(o.sim.settings).string());
  }
  if (!o.sim.planner.empty())
    companion_args.insert(companion_args.end(), {"--planner", o.sim.planner});
  if (!o.sim.map.empty())
    companion_args.insert(companion_args.end(), {"--map", fs::absolute(o.sim.map).string()});
  if (o.time_scale != 1.0)
    companion_args.insert(companion_args.end(), {"--time-scale", fmt::format("{}", o.time_scale)});
  return companion_args;
}

// The companion reads a set's mission from a file: as the set made it, before --map,
// --planner and --settings, which it applies itself.
std::string CompanionMission(const Options& o, const SimSetup& setup, const std::string& dir) {
  if (!setup.mission_set) return o.sim.mission;
  const std::string path = dir + "/mission.yaml";
  WriteFileAtomically(path, MissionToYaml(ResolveMissionSet(o.sim.mission).front()));
  return path;
}

int RunSitl(const Options& o) {
  // Unknown names fail before anything starts; --settings (read once) may name the controller.
  // A set of one mission (u-trap, maze, random-obstacles:1:SEED) runs as that mission.
  const SimSetup setup = SetupFromFlags("sitl", o.sim, /*single_mission=*/!MissionIsSet(o.sim));
  if (setup.missions.size() != 1)
    RaiseInputError(fmt::format(
        "--mission {}: a set of {} missions; ugv sitl runs one (e.g. random-obstacles:1:SEED)",
        o.sim.mission, setup.missions.size()));
  const Mission& mission = setup.missions.front();
  const std::string& controller = setup.options.controller;
  EnsureOutputDirectory(o.out, "--out");
  const std::string dir = fs::absolute(o.out).string();
  const std::string companion_mission = CompanionMission(o, setup, dir);
  fs::remove_all(dir + "/storage");
  for (const char* f : {"firmware.log", "companion.log", "result.json", "companion_path.csv"})
    fs::remove(dir + "/" + f);
  const std::string bin = ExecutableDir();
  const int fw_port = io::FreeUdpPort();
  int comp_port = io::FreeUdpPort();
  while (comp_port == fw_port) comp_port = io::FreeUdpPort();

  int serial_port = 0;
  const std::vector<std::string> fw_args =
      FirmwareArgs(o, bin, dir, fw_port, comp_port, &serial_port);
  ChildProcess firmware(fw_args, dir + "/firmware.log", dir + "/firmware.log");
  std::unique_ptr<SerialBridge> bridge;
  if (serial_port > 0) {
    bridge = std::make_unique<SerialBridge>(serial_port, io::SocketAddress{"127.0.0.1", fw_port},
                                            io::SocketAddress{"127.0.0.1", comp_port}, 10.0);
  }
  const std::vector<std::string> companion_args =
      CompanionArgs(o, bin, dir, companion_mission, controller, fw_port, comp_port);
  ChildProcess companion(companion_args, dir + "/companion.log", dir + "/companion.log");
  InterruptScope interrupt;
  nlohmann::json failsafe;
  bool killed = false;
  if (o.kill_companion_after_s > 0.0 &&
      !companion.Wait(o.kill_companion_after_s, InterruptScope::flag()) &&
      !InterruptScope::requested()) {
    companion.Kill();
    killed = true;
    failsafe = WatchFailsafe(comp_port, 3.0);
  }
  // Calibration (~5 s), the mission and the shutdown handshake.
  const bool done = companion.Wait(mission.timeout_s + 90.0, InterruptScope::flag());
  if (!done) companion.Stop(2.0);
  bridge.reset();
  const bool fw_clean = firmware.Stop(5.0);
  if (InterruptScope::requested()) {
    std::fflush(stdout);
    std::fprintf(stderr,
                 "ugv sitl: interrupted: stopped the companion and the firmware (logs in %s)\n",
                 dir.c_str());
    return InterruptScope::exit_code();
  }

  nlohmann::json j;
  if (killed) {
    j["success"] = false;
    j["termination"] = "companion-killed";
    j["failsafe"] = failsafe;
  } else if (fs::exists(dir + "/result.json")) {
    std::ifstream in(dir + "/result.json");
    j = nlohmann::json::parse(in);
  } else {
    j["success"] = false;
    j["termination"] = done ? "companion-failed" : "companion-timeout";
  }
  j["mission"] = mission.name;
  j["controller"] = controller;
  j["firmware"] = o.firmware;
  j["firmware_stopped_cleanly"] = fw_clean;
  j["companion_exit_status"] = companion.exit_status();

  // The same mission on the identified plant (--plant), for the sim-vs-"real" comparison.
  const SimResult sim = RunMission(mission, setup.options);
  j["simulation"] = MetricsJson(sim.metrics);
  j["simulation"]["plant"] = sim.plant_description;
  if (!killed && !o.no_plots && fs::exists(dir + "/companion.csv")) {
    WriteTrace(dir + "/simulation.csv", sim);
    PlotSitl(dir, mission, dir + "/simulation.csv", j);
  }
  WriteFileAtomically(dir + "/sitl.json", j.dump(2) + "\n");
  if (o.json) {
    fmt::print("{}\n", j.dump());
  } else {
    PrintSitl(o, mission, controller, j, failsafe, killed, sim);
    fmt::print("  outputs in {}\n", dir);
  }
  if (j.value("success", false) || killed) return kExitOk;
  std::fflush(stdout);
  std::fprintf(stderr, "ugv sitl: mission failed: '%s' (companion exit status %d; logs in %s)\n",
               j.value("termination", std::string("?")).c_str(), companion.exit_status(),
               dir.c_str());
  return kExitMissionFailed;
}

const bool kRegistered = RegisterCommand({
    "sitl",
    "Run a mission on the deployed stack: ugv-firmware on the twin + ugv-companion over "
    "MAVLink/UDP",
    45,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      MissionOptionSpec spec;
      spec.mission_required = false;
      spec.plant_help =
          "Plant of the simulation the SITL run is compared with: MODEL.json | twin (default as "
          "for simulate)";
      spec.seed_help = "Seed of the twin's sensor noise";
      spec.navigation = true;
      AddMissionOptions(app, o->sim, spec);
      app.add_option("--out", o->out, "Output directory (logs, traces, plots, sitl.json)")
          ->capture_default_str();
      app.add_option("--kill-companion-after", o->kill_companion_after_s,
                     "Kill the companion (SIGKILL) after this many seconds and check the "
                     "firmware's failsafe")
          ->check(CLI::Range(0.0, 600.0));
      app.add_option("--time-scale", o->time_scale,
                     "Run the firmware (its twin and clock) and the companion's control loop K "
                     "times faster than real time (host firmware only)")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 64.0));
      app.add_flag("--no-plots", o->no_plots, "Skip the plots");
      app.add_flag("--json", o->json, "Print one JSON object");
      app.add_option("--firmware", o->firmware,
                     "host: ugv-firmware on the twin; qemu: the Cortex-M4F image (twin compiled "
                     "in) in QEMU")
          ->capture_default_str()
          ->check(CLI::IsMember({"host", "qemu"}));
      app.add_option("--firmware-image", o->firmware_image,
                     "With --firmware qemu: the image (default: mcu/ugv_fw_mps2.elf of the build)");
      app.add_option(
             "--qemu-icount", o->qemu_icount,
             "With --firmware qemu: run QEMU with -icount shift=N (one guest instruction = 2^N "
             "ns), so "
             "the step times the image prints to firmware.log every 2 s are instruction counts")
          ->check(CLI::Range(0, 10));
      app.add_option("--qemu-nice", o->qemu_nice,
                     "With --firmware qemu: run QEMU at this niceness (default -10; -20 highest, 0 "
                     "unchanged; a "
                     "negative value needs root or CAP_SYS_NICE, else it is noted in firmware.log "
                     "and QEMU runs "
                     "unchanged)")
          ->check(CLI::Range(-20, 19));
      return [o]() { return RunSitl(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
