// ugv-companion: the companion computer's GNC process (EKF + APF + controller)
// driving the firmware over MAVLink v2 / UDP. Argument parsing and wiring only.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "program_cli.h"
#include "ugv/companion/companion.h"
#include "ugv/control/controller.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/output_files.h"
#include "ugv/io/signing_key.h"
#include "ugv/io/udp_socket.h"
#include "ugv/model/twin.h"
#include "ugv/sim/gnc_settings.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sim/sim_json.h"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

nlohmann::json ResultJson(const ugv::companion::CompanionResult& r) {
  using ugv::MetricsJson;
  const ugv::SimMetrics& m = r.metrics;
  const auto null = nlohmann::json(nullptr);
  auto num = [&](double v) { return std::isfinite(v) ? nlohmann::json(v) : null; };
  // A metric is reported only when it was measured: the mission metrics once the
  // mission ran (not when the firmware never answered or refused to arm), the
  // command metrics once a command was computed, the EKF errors against a truth.
  const bool ran = r.mission_started;
  const bool commanded = ran && m.steps > 0;
  auto mission = [&](double v) { return ran ? num(v) : null; };
  auto command = [&](double v) { return commanded ? num(v) : null; };
  nlohmann::json j = {
      {"success", r.ok()},
      {"termination", r.termination},
      {"message", r.message},
      {"time_to_goal_s", r.ok() ? num(m.time_s) : null},
      {"elapsed_s", mission(m.time_s)},
      {"path_length_m", mission(m.path_length_m)},
      {"max_abs_cross_track_m", mission(m.max_abs_cross_track_m)},
      {"rms_cross_track_m", mission(m.rms_cross_track_m)},
      {"min_clearance_m", mission(m.min_clearance_m)},
      {"saturation_fraction", command(m.saturation_fraction)},
      {"command_total_variation", command(m.command_total_variation)},
      {"control_effort_s", command(m.control_effort)},
      {"final_distance_m", mission(m.final_distance_m)},
      {"true_goal_reached", ran ? nlohmann::json(m.true_goal_reached) : null},
      {"steps", m.steps},
      {"truth_available", r.truth_available},
      {"ekf_rms_position_error_m", r.truth_available ? num(r.ekf_rms_position_error_m) : null},
      {"ekf_max_position_error_m", r.truth_available ? num(r.ekf_max_position_error_m) : null},
      {"ekf_rejected_measurements", r.ekf_rejected},
      {"calibrated_magnetometer", r.calibrated_here},
      {"status_texts", r.status_texts}};
  // Navigation as `ugv simulate --json` reports it: the stop reason of a stuck end and,
  // with a planner, the plans and the recoveries run.
  const nlohmann::json sim = MetricsJson(m);
  j["stop_reason"] = ran ? sim["stop_reason"] : null;
  for (const char* key : {"planner", "plans", "planned_length_m", "recoveries"})
    if (ran && sim.contains(key)) j[key] = sim[key];
  return j;
}

// The mission with --settings (read once) applied and the controller resolved for it.
void SetMissionAndController(ugv::companion::CompanionOptions& o, const std::string& mission,
                             const std::string& controller, bool controller_given,
                             const std::string& settings_file) {
  // A name, a file, or a set of one mission (u-trap, maze, random-obstacles:1:SEED).
  std::vector<ugv::Mission> missions = ugv::ResolveMissionSet(mission);
  if (missions.size() != 1)
    throw ugv::InputError(fmt::format("--mission {}: a set of {} missions; the companion runs one",
                                      mission, missions.size()));
  o.mission = std::move(missions.front());
  std::optional<ugv::GncSettings> settings;  // read once
  if (!settings_file.empty()) {
    try {
      settings = ugv::LoadGncSettings(settings_file);
    } catch (const ugv::InputError& e) {
      throw ugv::InputError(fmt::format("--settings: {}", e.what()));
    }
    o.mission = ugv::ApplyGncSettings(o.mission, *settings, "--settings " + settings_file);
  }
  o.controller =
      ugv::MissionController(o.mission,
                             ugv::ChooseController(controller, controller_given, settings,
                                                   "--settings " + settings_file, "--controller"),
                             "--controller");
}

// --planner, --map and --time-scale (the companion validates them: ApplyNavigationRequest).
void AddNavigationOptions(CLI::App& app, std::string& planner, std::string& map,
                          double& time_scale) {
  app.add_option("--planner", planner,
                 "Global planner: grid (A* on the inflated map from the EKF estimate, carrot "
                 "following, progress checking and recoveries) | none (the APF alone); default: "
                 "the mission's planner: key, else grid when the mission has obstacles or a map");
  app.add_option("--map", map,
                 "Occupancy map (ROS map_server YAML + PGM/PNG) in the mission frame: its "
                 "occupied cells are obstacles for the planner and for collisions (the planner "
                 "runs unless --planner none); default: the mission's map: key");
  app.add_option("--time-scale", time_scale,
                 "The firmware runs K times faster than real time (ugv-firmware --time-scale "
                 "K): step every Ts / K of wall time")
      ->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
  constexpr const char* kProgram = "ugv-companion";
  CLI::App app{
      "ugv-companion: companion GNC (EKF + APF + controller) driving the ugv firmware over "
      "MAVLink/UDP"};
  app.set_version_flag("--version", ugv::cli::VersionLine(kProgram), "Print the version and exit");
  std::string mission = "real", controller = "smc", udp_local = "127.0.0.1:14550",
              udp_remote = "127.0.0.1:14556";
  std::string key_file, ekf_file, out_dir, settings_file, planner, map;
  double time_scale = 1.0;
  bool json = false, no_calibrate = false, no_heading = false;
  double link_wait_s = 10.0;
  // The choices as the mission and controller registries give them.
  std::string missions, controllers;
  for (const auto& n : ugv::BuiltinMissionNames()) missions += n + " | ";
  for (const auto& e : ugv::MissionSets()) missions += e.syntax + " (one mission) | ";
  for (const auto& n : ugv::ControllerNames())
    controllers += (controllers.empty() ? "" : " | ") + n;
  app.add_option("--mission", mission, missions + "FILE.yaml")->capture_default_str();
  const CLI::Option* controller_option =
      app.add_option("--controller", controller, controllers)->capture_default_str();
  app.add_option(
      "--settings", settings_file,
      "Settings YAML (controller, its settings, APF gains; from ugv tune); its controller "
      "is the default of --controller");
  AddNavigationOptions(app, planner, map, time_scale);
  app.add_option("--udp-local", udp_local, "HOST:PORT where telemetry is received")
      ->capture_default_str();
  app.add_option("--udp-remote", udp_remote, "HOST:PORT of the firmware")->capture_default_str();
  app.add_option("--signing-key", key_file,
                 "File with the 32-byte signing secret as 64 hex characters");
  app.add_option("--ekf", ekf_file, "EKF parameter file (default: config/ekf.yaml)");
  app.add_option("--out", out_dir, "Directory for the trace (companion.csv) and result.json");
  app.add_option("--link-wait", link_wait_s, "Seconds to wait for the firmware")
      ->capture_default_str()
      ->check(ugv::cli::FiniteRange(0.1, 600.0, "s"));
  app.add_flag("--no-calibrate", no_calibrate,
               "Do not calibrate the magnetometer (arming then needs a stored calibration)");
  app.add_flag("--no-heading", no_heading,
               "No magnetometer heading in the EKF (encoders and gyro only)");
  app.add_flag("--json", json, "Print the result as one JSON object");
  if (const auto exit_code = ugv::cli::ParseCommandLine(app, argc, argv, kProgram))
    return *exit_code;
  try {
    namespace io = ugv::io;
    ugv::CheckOutputsAreNotInputs({{"--mission", mission},
                                   {"--ekf", ekf_file},
                                   {"--settings", settings_file},
                                   {"--map", map},
                                   {"--signing-key", key_file}},
                                  {{"--out", out_dir, ugv::OutputKind::kDirectoryOfFiles}});
    ugv::companion::CompanionOptions o;
    SetMissionAndController(o, mission, controller, controller_option->count() > 0, settings_file);
    o.ekf = ugv::LoadEkfParams(ekf_file.empty() ? ugv::DefaultEkfParamsPath() : ekf_file);
    o.wheel_radius_m = ugv::LoadTwinParams(ugv::DefaultTwinParamsPath()).geometry.wheel_radius_m;
    o.calibrate = !no_calibrate;
    o.use_heading = !no_heading;
    o.link_wait_s = link_wait_s;
    o.planner = planner;
    o.map = map;
    o.time_scale = time_scale;
    o.stop = &g_stop;
    if (!key_file.empty()) o.link.key = io::ReadSigningKeyFile(key_file, "--signing-key");
    io::UdpSocket socket(io::ParseSocketAddress(udp_local, "--udp-local"),
                         io::ParseSocketAddress(udp_remote, "--udp-remote"), "--udp-local");
    struct sigaction sa {};
    sa.sa_handler = OnSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);  // its terminal closed: stop as on SIGTERM
    ugv::companion::Companion companion(socket, o);
    if (!out_dir.empty()) ugv::EnsureOutputDirectory(out_dir, "--out");
    const ugv::companion::CompanionResult r = companion.Run();
    const nlohmann::json j = ResultJson(r);
    if (!out_dir.empty()) {
      ugv::companion::WriteCompanionTrace(out_dir + "/companion.csv", r);
      if (!r.planned_path.empty())
        ugv::companion::WritePathCsv(out_dir + "/companion_path.csv", r.planned_path);
      ugv::WriteFileAtomically(out_dir + "/result.json", j.dump(2) + "\n");
    }
    if (json) {
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("%s: %s%s%s\n", o.mission.name.c_str(), r.termination.c_str(),
                  r.message.empty() ? "" : " — ", r.message.c_str());
    }
    return r.ok() ? 0 : 3;
  } catch (const ugv::InputError& e) {
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  } catch (const std::exception& e) {
    ugv::cli::PrintError(kProgram, e.what());
    return 1;
  }
}
