// ugv demo: the end-to-end workflow on the bundled defaults, each step run by
// the same command a user would type (so the demo shows the real CLI):
//   1. identify the thesis-preset NARX from the default dataset;
//   2. simulate the three thesis missions with smc and pid on that model;
//   3. run the `real` mission on the deployed stack in software-in-the-loop;
//   4. one summary table with the thesis's numbers beside ours. The default data is
//      synthetic (recorded on the digital twin), the thesis's was recorded on the robot:
//      the summary says so beside every fit.
// ugv demo --deployed: the thesis's workflow on the deployed stack (docs/deployed.md):
//   1. record the identification experiments through ugv-firmware (on the twin) with
//      `ugv record --firmware`, in real time, and the same protocol directly on the
//      twin with `ugv record` (the reference of the round trip);
//   2. identify the thesis preset from both; 3. simulate the thesis missions on the
//   model from the firmware recording; 4. the SITL mission, compared with the
//   simulation on that model; 5. the same summary, plus the round trip: the two
//   datasets' validation fits side by side.

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <tuple>

#include "command.h"
#include "interrupt.h"
#include "process.h"
#include "record_firmware.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/output_files.h"
#include "ugv/io/udp_socket.h"

namespace ugv::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kDefaultData = std::string(UGV_SOURCE_DIR) + "/data/devastator/dataset.yaml";

struct Options {
  std::string out = "out/demo";
  std::string data = kDefaultData;
  bool skip_sitl = false;
  // --deployed
  bool deployed = false;
  int samples = 600;
  std::string experiments = "2,1,2,1";
  std::uint64_t seed = 20240611;
  double time_scale = 1.0;
};

// Thrown by RunStep when SIGINT/SIGTERM stopped the step.
struct Interrupted {
  std::string step;
};

// Runs `ugv ARGS...` (with --json when `json`), its stdout into DIR/NAME.json (or
// NAME.out), its stderr into DIR/NAME.log; returns the parsed object (or, without
// --json, {"exit_status": N}, which must be 0).
json RunStep(const std::string& dir, const std::string& name, std::vector<std::string> args,
             double timeout_s, bool with_json = true) {
  const auto t0 = std::chrono::steady_clock::now();
  args.insert(args.begin(), ExecutableDir() + "/ugv");
  if (with_json) args.push_back("--json");
  const std::string out = dir + "/" + name + (with_json ? ".json" : ".out"),
                    err = dir + "/" + name + ".log";
  fs::remove(out);
  fs::remove(err);
  ChildProcess p(args, out, err);
  if (!p.Wait(timeout_s, InterruptScope::flag())) {
    p.Stop(5.0);
    if (InterruptScope::requested()) throw Interrupted{name};
    throw InputError(
        fmt::format("demo step '{}' did not finish within {} s (log: {})", name, timeout_s, err));
  }
  json j;
  if (with_json) {
    std::ifstream in(out);
    try {
      in >> j;
    } catch (const std::exception&) {
      throw InputError(fmt::format("demo step '{}' failed with status {} (log: {})", name,
                                   p.exit_status(), err));
    }
  } else if (p.exit_status() != 0) {
    throw InputError(
        fmt::format("demo step '{}' failed with status {} (log: {})", name, p.exit_status(), err));
  }
  j["exit_status"] = p.exit_status();
  j["_wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return j;
}

std::string Num(const json& j, const char* key, const char* fmt_spec = "{:.2f}") {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  return fmt::format(fmt::runtime(fmt_spec), j[key].get<double>());
}

// "97.05 %" for a number, "-" for a missing or null one (a diverged free run).
std::string Pct(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return "-";
  return fmt::format("{:.2f} %", j[key].get<double>());
}

struct Run {
  std::string mission, controller;
  json r;
};

// `ugv identify --preset thesis` on a dataset; prints the fits.
json Identify(const std::string& dir, const std::string& name, const std::string& data,
              const std::string& model) {
  const json id =
      RunStep(dir, name, {"identify", "--data", data, "--preset", "thesis", "--out", model}, 900.0);
  const auto& ev = id["estimation"]["outputs"];
  const auto& vv = id["validation"]["outputs"];
  for (std::size_t i = 0; i < vv.size(); ++i)
    fmt::print(
        "   {:<18} estimation one-step fit {:>8}   validation free-run fit {:>8} "
        "(held inputs, as the plant runs it: {})\n",
        vv[i]["name"].get<std::string>(), Pct(ev[i], "fit_prediction_pct"),
        Pct(vv[i], "fit_simulation_pct"), Pct(vv[i], "fit_simulation_held_pct"));
  fmt::print("   fitted in {:.1f} s; model {}\n", id.value("fit_time_s", 0.0), model);
  return id;
}

// The three thesis missions with smc and pid on `model`, the APF alone (`--planner none`)
// as in the thesis.
std::vector<Run> SimulateMissions(const std::string& dir, const std::string& model) {
  std::vector<Run> runs;
  for (const char* mission : {"obstacle-free", "obstacles", "real"}) {
    for (const char* controller : {"smc", "pid"}) {
      const std::string name = fmt::format("simulate_{}_{}", mission, controller);
      runs.push_back(
          {mission, controller,
           RunStep(dir, name,
                   {"simulate", "--mission", mission, "--controller", controller, "--plant", model,
                    "--planner", "none", "--out", dir + "/simulate/" + mission},
                   300.0)});
      const json& r = runs.back().r;
      fmt::print("   {:<14} {:<4} {:<8} {:>6} s\n", mission, controller,
                 r.value("termination", "?"), Num(r, "time_to_goal_s", "{:.1f}"));
    }
  }
  return runs;
}

// The 'real' mission in SITL, compared with the simulation on `model`.
json Sitl(const std::string& dir, const std::string& model) {
  const json sitl = RunStep(dir, "sitl",
                            {"sitl", "--mission", "real", "--controller", "smc", "--plant", model,
                             "--out", dir + "/sitl"},
                            300.0);
  fmt::print("   {} in {} s, EKF RMS position error {} m (simulation on the model: {} s)\n",
             sitl.value("termination", "?"), Num(sitl, "time_to_goal_s", "{:.1f}"),
             Num(sitl, "ekf_rms_position_error_m", "{:.3f}"),
             sitl.contains("simulation") ? Num(sitl["simulation"], "time_to_goal_s", "{:.1f}")
                                         : std::string("-"));
  return sitl;
}

constexpr const char* kRow = "{:<62} {:>34} {:>30}\n";

// The summary, with the thesis's own results beside ours (thesis §2.4, §4.3, §5.2).
// The fits are not like for like: ours are on the data given (by default synthetic,
// recorded on the twin), the thesis's on data recorded on the real robot.
void PrintSummary(const std::string& data_note, const std::string& ours_data, const json& id,
                  const std::vector<Run>& runs, const json* sitl) {
  const auto& ev = id["estimation"]["outputs"];
  const auto& vv = id["validation"]["outputs"];
  fmt::print("\n== summary (thesis results from its §2.4, §4.3, §5.2)\n{}\n", data_note);
  fmt::print(fmt::runtime(kRow), "", "this run", "thesis");
  for (std::size_t i = 0; i < vv.size(); ++i) {
    const std::string name = vv[i]["name"].get<std::string>();
    fmt::print(fmt::runtime(kRow), fmt::format("NARX fit {} (estimation, one-step)", name),
               fmt::format("{} ({})", Pct(ev[i], "fit_prediction_pct"), ours_data),
               fmt::format("{} (real robot data)", i == 0 ? "90.09 %" : "90.87 %"));
    fmt::print(fmt::runtime(kRow), fmt::format("NARX fit {} (validation, free run)", name),
               fmt::format("{} ({})", Pct(vv[i], "fit_simulation_pct"), ours_data), "not reported");
    fmt::print(
        fmt::runtime(kRow), fmt::format("NARX fit {} (validation, held-input free run)", name),
        fmt::format("{} ({})", Pct(vv[i], "fit_simulation_held_pct"), ours_data), "not reported");
  }
  // Thesis §4.3 gives no time for the obstacle-free and obstacles missions (only that the
  // old PID took about as long); the ≈ 7 s of §5.2 is the simulated "real" mission.
  const char* thesis_sim[][2] = {{"straight, max|y| < 0.05 m", "old PID: similar time"},
                                 {"goal, avoids all", "old PID: similar time"},
                                 {"≈ 7 s simulated (robot 9.1 s)", "-"}};
  int m = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const json& r = runs[i].r;
    std::string ours = fmt::format(
        "{} {} s, xt {} m", r.value("success", false) ? "goal" : r.value("termination", "?"),
        Num(r, "time_to_goal_s", "{:.1f}"), Num(r, "max_abs_cross_track_m", "{:.3f}"));
    if (runs[i].mission == "obstacles")
      ours += fmt::format(", clr {} m", Num(r, "min_clearance_m", "{:.2f}"));
    fmt::print(fmt::runtime(kRow),
               fmt::format("simulate {} / {}", runs[i].mission, runs[i].controller), ours,
               thesis_sim[m][runs[i].controller == "smc" ? 0 : 1]);
    if (i % 2 == 1) ++m;
  }
  if (sitl != nullptr) {
    const json& j = *sitl;
    fmt::print(
        fmt::runtime(kRow), "SITL real / smc (firmware + companion)",
        fmt::format("{} {} s, xt {} m",
                    j.value("success", false) ? "goal" : j.value("termination", "?"),
                    Num(j, "time_to_goal_s", "{:.1f}"), Num(j, "max_abs_cross_track_m", "{:.3f}")),
        "real robot: 9.1 s, worse path");
    fmt::print(fmt::runtime(kRow), "SITL EKF position error RMS / max",
               fmt::format("{} / {} m", Num(j, "ekf_rms_position_error_m", "{:.3f}"),
                           Num(j, "ekf_max_position_error_m", "{:.3f}")),
               "not measured");
  }
}

// Exit status from the missions: 0, or kExitMissionFailed naming the failed ones.
int Verdict(const std::string& dir, const std::vector<Run>& runs, const json* sitl) {
  std::vector<std::string> failed;
  for (const Run& r : runs)
    if (!r.r.value("success", false)) failed.push_back(r.mission + "/" + r.controller);
  if (sitl != nullptr && !sitl->value("success", false)) failed.push_back("sitl real/smc");
  if (failed.empty()) return kExitOk;
  std::string list;
  for (const auto& f : failed) list += (list.empty() ? "" : ", ") + f;
  std::fflush(stdout);
  std::fprintf(stderr, "ugv demo: mission failed: %s (details in %s)\n", list.c_str(), dir.c_str());
  return kExitMissionFailed;
}

// summary.json: the numbers of the summary, for scripts and tests.
void WriteSummaryJson(const std::string& dir, const json& id, const std::vector<Run>& runs,
                      const json* sitl, json extra) {
  json j = std::move(extra);
  j["identify"] = id;
  for (const Run& r : runs) j["simulate"][r.mission + "/" + r.controller] = r.r;
  if (sitl != nullptr) j["sitl"] = *sitl;
  WriteFileAtomically(dir + "/summary.json", j.dump(2) + "\n");
}

double Elapsed(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int RunDemo(const Options& o) {
  EnsureOutputDirectory(o.out, "--out");
  const std::string dir = fs::absolute(o.out).string();
  const std::string model = dir + "/devastator_narx_thesis.json";
  const auto t0 = std::chrono::steady_clock::now();

  fmt::print(
      "== 1/3 identify the thesis-preset NARX (2x2, wavelet networks of 77/87 units) from {}\n",
      o.data);
  const json id = Identify(dir, "identify", o.data, model);
  fmt::print("\n== 2/3 simulate the thesis missions on the identified plant\n");
  const std::vector<Run> runs = SimulateMissions(dir, model);
  json sitl;
  if (!o.skip_sitl) {
    fmt::print(
        "\n== 3/3 run the 'real' mission in software-in-the-loop: ugv-firmware on the twin + "
        "ugv-companion\n");
    sitl = Sitl(dir, model);
  }
  const bool synthetic = fs::weakly_canonical(o.data) == fs::weakly_canonical(kDefaultData);
  const std::string note =
      synthetic
          ? "NARX fits: fit on synthetic twin data (data/devastator, recorded by `ugv record` on "
            "the\n"
            "digital twin); thesis fit on real robot data. Not the same data: compare with care."
          : fmt::format("NARX fits: fit on {}; thesis fit on real robot data.", o.data);
  const json* sitl_ptr = o.skip_sitl ? nullptr : &sitl;
  PrintSummary(note, synthetic ? "synthetic twin data" : "given data", id, runs, sitl_ptr);
  WriteSummaryJson(dir, id, runs, sitl_ptr, {{"data", o.data}});
  fmt::print("\nplots and data in {} (simulate/*/, sitl/), total {:.0f} s\n", dir, Elapsed(t0));
  return Verdict(dir, runs, sitl_ptr);
}

// The protocol flags both recordings take.
std::vector<std::string> ProtocolArgs(const Options& o) {
  return {"--samples", std::to_string(o.samples), "--experiments", o.experiments,
          "--seed",    std::to_string(o.seed),    "--force"};
}

// Step 1 of the deployed demo: `ugv record --firmware` against a ugv-firmware on the twin.
void RecordThroughFirmware(const Options& o, const std::string& dir, const std::string& fw_data,
                           double record_s) {
  fs::remove_all(dir + "/storage");
  const int fw_port = io::FreeUdpPort();
  int rec_port = io::FreeUdpPort();
  while (rec_port == fw_port) rec_port = io::FreeUdpPort();
  const std::string fw_addr = fmt::format("127.0.0.1:{}", fw_port),
                    rec_addr = fmt::format("127.0.0.1:{}", rec_port);
  ChildProcess firmware(
      {ExecutableDir() + "/ugv-firmware", "--udp-local", fw_addr, "--udp-remote", rec_addr,
       "--storage", dir + "/storage", "--shell-port", "-1", "--no-terminal", "--seed",
       std::to_string(o.seed), "--time-scale", fmt::format("{}", o.time_scale),
       // The client's keep-alive runs on real time: the same margin in the firmware's time.
       "--link-timeout", fmt::format("{}", 0.5 * o.time_scale)},
      dir + "/firmware.log", dir + "/firmware.log");
  std::vector<std::string> args = {"record",       "--firmware", "--udp-local", rec_addr,
                                   "--udp-remote", fw_addr,      "--out",       fw_data};
  const std::vector<std::string> protocol_args = ProtocolArgs(o);
  args.insert(args.end(), protocol_args.begin(), protocol_args.end());
  const json rec = RunStep(dir, "record_firmware", args, record_s + 120.0, false);
  firmware.Stop(5.0);
  fmt::print("   {} in {:.0f} s (firmware log {}/firmware.log, its own logs in {}/storage)\n",
             fw_data, rec["_wall_s"].get<double>(), dir, dir);
}

// The round trip: the same protocol through the firmware and directly on the twin,
// by the validation fits of one-step prediction and of the free run.
json RoundTrip(const json& id, const json& id_twin) {
  json round_trip;
  const auto& vf = id["validation"]["outputs"];
  const auto& vt = id_twin["validation"]["outputs"];
  // The free run's entries stay at the top of each wheel (the summary's format before
  // the one-step ones were added), the one-step ones under "prediction".
  for (const auto& [key, label, worst_key, nested] :
       {std::tuple{"fit_prediction_pct", "one-step", "max_abs_prediction_difference_pp", true},
        std::tuple{"fit_simulation_pct", "free run", "max_abs_difference_pp", false}}) {
    double worst = 0.0;
    for (std::size_t i = 0; i < vf.size() && i < vt.size(); ++i) {
      const std::string name = vf[i]["name"].get<std::string>();
      const bool both = vf[i][key].is_number() && vt[i][key].is_number();
      const double d = both ? vf[i][key].get<double>() - vt[i][key].get<double>() : NAN;
      if (both) worst = std::max(worst, std::abs(d));
      json& entry = nested ? round_trip[name]["prediction"] : round_trip[name];
      entry["through_firmware_pct"] = vf[i][key];
      entry["direct_twin_pct"] = vt[i][key];
      entry["difference_pp"] = both ? json(d) : json(nullptr);
      fmt::print(fmt::runtime(kRow), fmt::format("round trip {} (validation {})", name, label),
                 fmt::format("{} / {} direct", Pct(vf[i], key), Pct(vt[i], key)),
                 both ? fmt::format("difference {:+.2f} points", d) : std::string("-"));
    }
    round_trip[worst_key] = worst;
  }
  return round_trip;
}

int RunDeployed(const Options& o) {
  // The protocol is checked before anything starts: `ugv record`'s check, and the round
  // trip needs experiments of both roles.
  const RecordingProtocol protocol = ProtocolFromFlags(o.samples, o.experiments);
  if (protocol.constant_estimation + protocol.joystick_estimation == 0 ||
      protocol.constant_validation + protocol.joystick_validation == 0)
    throw InputError(fmt::format(
        "--experiments {}: at least one estimation and one validation experiment", o.experiments));
  EnsureOutputDirectory(o.out, "--out");
  const std::string dir = fs::absolute(o.out).string();
  const std::string fw_data = dir + "/data_firmware", twin_data = dir + "/data_twin";
  const std::string model = dir + "/narx_from_firmware.json",
                    twin_model = dir + "/narx_from_twin.json";
  const auto t0 = std::chrono::steady_clock::now();
  const int n_experiments = protocol.constant_estimation + protocol.constant_validation +
                            protocol.joystick_estimation + protocol.joystick_validation;
  // Each experiment: its samples in the firmware's time, then about 2 s of wall time to come to
  // rest.
  const double record_s = n_experiments * (o.samples * 0.1 / o.time_scale + 2.0);

  fmt::print(
      "== 1/5 record {} experiments of {} samples through ugv-firmware on the twin ({}, about "
      "{:.0f} s)\n",
      n_experiments, o.samples,
      o.time_scale == 1.0 ? std::string("real time")
                          : fmt::format("{:g} x real time", o.time_scale),
      record_s);
  RecordThroughFirmware(o, dir, fw_data, record_s);
  fmt::print(
      "\n== 2/5 record the same protocol directly on the twin (the round trip's reference)\n");
  {
    std::vector<std::string> args = {"record", "--out", twin_data};
    const std::vector<std::string> protocol_args = ProtocolArgs(o);
    args.insert(args.end(), protocol_args.begin(), protocol_args.end());
    RunStep(dir, "record_twin", args, 300.0, false);
    fmt::print("   {}\n", twin_data);
  }

  fmt::print(
      "\n== 3/5 identify the thesis-preset NARX from the firmware recording, then from the direct "
      "one\n");
  const json id = Identify(dir, "identify_firmware", fw_data + "/dataset.yaml", model);
  const json id_twin = Identify(dir, "identify_twin", twin_data + "/dataset.yaml", twin_model);

  fmt::print("\n== 4/5 simulate the thesis missions on the model from the firmware recording\n");
  const std::vector<Run> runs = SimulateMissions(dir, model);
  fmt::print(
      "\n== 5/5 the 'real' mission in SITL (ugv-firmware on the twin + ugv-companion), beside the "
      "simulation on that model\n");
  const json sitl = Sitl(dir, model);

  PrintSummary(
      "NARX fits: fit on data recorded through ugv-firmware on the digital twin (synthetic) by\n"
      "`ugv record --firmware`; thesis fit on real robot data. Not the same data: compare with "
      "care.",
      "through the firmware", id, runs, &sitl);
  const json round_trip = RoundTrip(id, id_twin);
  WriteSummaryJson(
      dir, id, runs, &sitl,
      {{"deployed", true},
       {"identify_twin", id_twin},
       {"round_trip", round_trip},
       {"protocol", {{"samples", o.samples}, {"experiments", o.experiments}, {"seed", o.seed}}}});
  fmt::print(
      "\ndatasets, models, plots in {} (data_firmware/, data_twin/, simulate/*/, sitl/), total "
      "{:.0f} s\n",
      dir, Elapsed(t0));
  return Verdict(dir, runs, &sitl);
}

int RunDemoInterruptible(const Options& o) {
  InterruptScope interrupt;
  try {
    return o.deployed ? RunDeployed(o) : RunDemo(o);
  } catch (const Interrupted& i) {
    std::fflush(stdout);
    std::fprintf(stderr, "ugv demo: interrupted during step '%s'; the finished steps are in %s\n",
                 i.step.c_str(), o.out.c_str());
    return InterruptScope::exit_code();
  }
}

const bool kRegistered = RegisterCommand({
    "demo",
    "End-to-end demo on the bundled defaults: identify -> simulate the thesis missions -> SITL "
    "mission",
    1,
    [](CLI::App& app) -> RunFn {
      auto o = std::make_shared<Options>();
      app.add_option("--out", o->out, "Output directory")->capture_default_str();
      CLI::Option* data = app.add_option("--data", o->data, "Dataset manifest to identify from")
                              ->capture_default_str();
      app.add_flag("--skip-sitl", o->skip_sitl, "Leave out the software-in-the-loop step");
      CLI::Option* deployed = app.add_flag("--deployed", o->deployed,
                                           "The workflow on the deployed stack: record through "
                                           "ugv-firmware, identify, simulate, SITL");
      deployed->excludes(data);
      app.add_option("--samples", o->samples,
                     "With --deployed: samples per experiment (Ts = 0.1 s, real time)")
          ->capture_default_str()
          ->check(CLI::Range(10, 100000))
          ->needs(deployed);
      app.add_option("--experiments", o->experiments,
                     "With --deployed: counts CE,CV,JE,JV of constant-PWM and joystick experiments "
                     "for estimation "
                     "and validation")
          ->capture_default_str()
          ->needs(deployed);
      app.add_option("--seed", o->seed,
                     "With --deployed: seed of the protocol and the twin's noise")
          ->capture_default_str()
          ->needs(deployed);
      app.add_option(
             "--time-scale", o->time_scale,
             "With --deployed: record with the firmware and the twin K times faster than real time")
          ->capture_default_str()
          ->check(CLI::Range(1.0, 16.0))
          ->needs(deployed);
      app.footer(
          "--deployed records in real time unless --time-scale: the default protocol (6 "
          "experiments of 60 s)\n"
          "takes about 7 minutes, then two identifications, six simulations and the SITL mission "
          "(real\n"
          "time). The summary adds the\n"
          "round trip: the validation fits of the firmware recording beside those of the same "
          "protocol\n"
          "recorded directly on the twin.");
      return [o]() { return RunDemoInterruptible(*o); };
    },
});

}  // namespace
}  // namespace ugv::cli
