#include "sim_report.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>

#include "interrupt.h"
#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/output_files.h"
#include "ugv/core/yaml_io.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/stop_reason.h"

namespace ugv::cli {
namespace {

// Points as a CSV of x_m, y_m (a map's occupied cells, a planned path) for the plots.
void WritePointsCsv(const std::string& path, const std::vector<Vec2>& points) {
  std::vector<double> x, y;
  for (const Vec2& p : points) {
    x.push_back(p.x);
    y.push_back(p.y);
  }
  WriteCsv(path, {"x_m", "y_m"}, {x, y});
}

// The PNG terminal this gnuplot has (pngcairo preferred), or "" without gnuplot.
const std::string& PngTerminal() {
  static const std::string terminal = [] {
    if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return std::string();
    if (std::system("gnuplot -e 'set terminal pngcairo' >/dev/null 2>&1") == 0)
      return std::string("pngcairo size 900,600 font 'Sans,10'");
    return std::string("png size 900,600");
  }();
  return terminal;
}

// The name of the mission whose outputs a STEM_mission.yaml claims.
std::string OwnerName(const std::string& marker) {
  try {
    return LoadMission(marker).name;
  } catch (const std::exception&) {
    return "(unreadable)";
  }
}

// Outputs are named after the mission; the mission's own YAML beside them says
// whose they are, so that a different mission of the same name (or a name
// that sanitises to the same stem) is refused instead of overwriting them.
// Rerunning the same mission into the same directory replaces its files.
std::string ClaimStem(const std::string& dir, const Mission& m, const std::string& raw_stem) {
  const std::string stem = SafeFileStem(raw_stem);
  EnsureOutputDirectory(dir, "--out");
  const std::string marker = dir + "/" + stem + "_mission.yaml";
  const std::string yaml = MissionToYaml(m);
  if (std::filesystem::exists(marker)) {
    const std::optional<std::string> old = ReadInputFile(marker, kMaxYamlFileBytes, "a mission");
    if (old != yaml) {
      const std::string owner = OwnerName(marker);
      throw InputError(
          owner == m.name
              ? fmt::format("--out {}: already holds the outputs '{}*' of a different mission "
                            "named '{}' (see {}); choose another --out or remove those files",
                            dir, stem, owner, marker)
              : fmt::format("--out {}: already holds the outputs '{}*' of mission '{}' (see {}); "
                            "mission '{}' has the same file stem: choose another --out or remove "
                            "those files",
                            dir, stem, owner, marker, m.name));
    }
  }
  WriteFileAtomically(marker, yaml);
  return stem;
}

}  // namespace

bool RunGnuplot(const std::string& dir, const std::string& script_name, const std::string& script) {
  WriteFileAtomically(dir + "/" + script_name, script);
  if (PngTerminal().empty()) {
    std::fprintf(stderr, "warning: gnuplot not found; wrote %s/%s but no PNG\n", dir.c_str(),
                 script_name.c_str());
    return false;
  }
  const std::string cmd =
      fmt::format("cd '{}' && gnuplot '{}' 2>'{}.log'", dir, script_name, script_name);
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "warning: gnuplot failed on %s/%s (see %s.log)\n", dir.c_str(),
                 script_name.c_str(), script_name.c_str());
    return false;
  }
  std::filesystem::remove(dir + "/" + script_name + ".log");
  return true;
}

std::string PlotHeader() {
  return fmt::format(
      "set terminal {}\nset datafile separator ','\nset datafile columnheaders\nset grid\nset "
      "offsets 0, 0, graph 0.05, graph 0.05\n",
      PngTerminal().empty() ? "png" : PngTerminal());
}

std::string WriteScene(const std::string& dir, const Mission& m, const std::string& stem) {
  std::vector<double> ox, oy, orad, oinf;
  for (const Obstacle& o : m.obstacles) {
    ox.push_back(o.position_m.x);
    oy.push_back(o.position_m.y);
    orad.push_back(o.radius_m + m.collision_radius_m);
    oinf.push_back(o.radius_m + m.apf.rho0_m);
  }
  std::string plot;
  if (m.map != nullptr) {
    std::vector<Vec2> cells;
    const OccupancyGrid& g = m.map->distance.grid;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x)
        if (g.At({x, y}) == CellState::kOccupied) cells.push_back(g.CentreOf({x, y}));
    WritePointsCsv(dir + "/" + stem + "_map.csv", cells);
    plot += fmt::format(
        "'{0}_map.csv' using 'x_m':'y_m' with points pt 5 ps 0.3 lc rgb '#444444' "
        "title 'map (occupied)', ",
        stem);
  }
  if (!m.obstacles.empty()) {
    WriteCsv(dir + "/" + stem + "_obstacles.csv", {"x_m", "y_m", "collision_r_m", "influence_r_m"},
             {ox, oy, orad, oinf});
    plot += fmt::format(
        "'{0}_obstacles.csv' using 'x_m':'y_m':'influence_r_m' with circles lc rgb '#dddddd' fs "
        "transparent solid 0.4 "
        "noborder title 'APF influence {1} m', "
        "'{0}_obstacles.csv' using 'x_m':'y_m':'collision_r_m' with circles lc rgb '#cc3333' fs "
        "solid 0.6 "
        "title 'obstacle + collision radius', ",
        stem, FormatDouble(m.apf.rho0_m));
  }
  if (!m.unmapped_obstacles.empty()) {
    std::vector<double> ux, uy, ur;
    for (const Obstacle& o : m.unmapped_obstacles) {
      ux.push_back(o.position_m.x);
      uy.push_back(o.position_m.y);
      ur.push_back(o.radius_m + m.collision_radius_m);
    }
    WriteCsv(dir + "/" + stem + "_unmapped.csv", {"x_m", "y_m", "collision_r_m"}, {ux, uy, ur});
    plot += fmt::format(
        "'{0}_unmapped.csv' using 'x_m':'y_m':'collision_r_m' with circles lc rgb '#9467bd' fs "
        "solid 0.5 title 'unmapped obstacle + collision radius (the scanner sees it)', ",
        stem);
  }
  // Start and goal come from a file too: gnuplot's '+' pseudo-file would stretch the
  // autoscaled axes to its default sampling range.
  WriteCsv(dir + "/" + stem + "_goal.csv", {"x_m", "y_m", "r_m"},
           {{m.goal_m.x, m.start.x_m}, {m.goal_m.y, m.start.y_m}, {m.goal_tolerance_m, 0.0}});
  plot += fmt::format(
      "'{0}_goal.csv' using 'x_m':'y_m':'r_m' every ::0::0 with circles lc rgb '#33aa33' fs solid "
      "0.3 title 'goal ({1} m)', '{0}_goal.csv' using 'x_m':'y_m' every ::1::1 with points pt 5 "
      "ps 1.5 lc rgb 'black' title 'start'",
      stem, FormatDouble(m.goal_tolerance_m));
  return plot;
}

int MissionExitStatus(const std::string& command, const std::vector<SimResult>& runs, bool strict) {
  std::fflush(stdout);
  for (const SimResult& r : runs)
    if (r.metrics.termination == Termination::kPlantFault) {
      std::fprintf(stderr,
                   "ugv %s: error: plant %s returned a non-finite wheel speed at t = %.2f s with "
                   "%s (its free run diverged): the model cannot be used as a plant\n",
                   command.c_str(), r.plant_description.c_str(), r.metrics.time_s,
                   r.controller.c_str());
      return kExitError;
    }
  int status = kExitOk;
  for (const SimResult& r : runs)
    if (!r.metrics.success && strict) {
      std::fprintf(stderr,
                   "ugv %s: mission failed: %s ended '%s' after %.1f s, %.3f m from the goal%s\n",
                   command.c_str(), r.controller.c_str(), TerminationName(r.metrics.termination),
                   r.metrics.time_s, r.metrics.final_distance_m,
                   r.metrics.termination == Termination::kStuck
                       ? (": " + StopReasonText(r.metrics.stop)).c_str()
                       : "");
      status = kExitMissionFailed;
    }
  return status;
}

namespace {
constexpr StopCause kStuckCauses[] = {StopCause::kDeadZone, StopCause::kBlocked,
                                      StopCause::kOscillating, StopCause::kNoProgress,
                                      StopCause::kNoPath};
int CountCause(const std::vector<SimMetrics>& runs, StopCause c) {
  int n = 0;
  for (const SimMetrics& m : runs) n += m.termination == Termination::kStuck && m.stop.cause == c;
  return n;
}
int CountEnd(const std::vector<SimMetrics>& runs, Termination t) {
  int n = 0;
  for (const SimMetrics& m : runs) n += m.termination == t;
  return n;
}
}  // namespace

nlohmann::json TerminationsJson(const std::vector<SimMetrics>& runs) {
  return {{"goal", CountEnd(runs, Termination::kGoal)},
          {"collision", CountEnd(runs, Termination::kCollision)},
          {"timeout", CountEnd(runs, Termination::kTimeout)},
          {"stuck", CountEnd(runs, Termination::kStuck)},
          {"plant_fault", CountEnd(runs, Termination::kPlantFault)}};
}

nlohmann::json StuckCausesJson(const std::vector<SimMetrics>& runs) {
  nlohmann::json j = nlohmann::json::object();
  for (StopCause c : kStuckCauses) j[StopCauseName(c)] = CountCause(runs, c);
  return j;
}

std::string StuckCausesText(const std::vector<SimMetrics>& runs) {
  std::string text;
  for (StopCause c : kStuckCauses)
    if (const int n = CountCause(runs, c); n > 0)
      text += fmt::format("{}{} {}", text.empty() ? "" : ", ", StopCauseName(c), n);
  return text;
}

nlohmann::json SetTotalJson(const std::vector<SimMetrics>& runs) {
  int successes = 0;
  for (const SimMetrics& m : runs) successes += m.success;
  return {{"missions", runs.size()},
          {"successes", successes},
          {"success_rate", runs.empty() ? 0.0 : static_cast<double>(successes) / runs.size()},
          {"terminations", TerminationsJson(runs)},
          {"stuck_causes", StuckCausesJson(runs)}};
}

void PrintSetHeader() {
  fmt::print("{:<36} {:>11} {:>7} {:>8} {:>8}  {}\n", "mission", "result", "time_s", "path_m",
             "final_m", "why it stopped");
}

void PrintSetRow(const std::string& mission, const SimMetrics& m) {
  fmt::print("{:<36} {:>11} {:>7.1f} {:>8.3f} {:>8.3f}  {}\n", mission,
             TerminationName(m.termination), m.time_s, m.path_length_m, m.final_distance_m,
             m.termination == Termination::kStuck ? StopReasonText(m.stop) : std::string());
}

void PrintSetTotal(const std::string& label, const std::vector<SimMetrics>& runs) {
  int successes = 0;
  for (const SimMetrics& m : runs) successes += m.success;
  const std::string causes = StuckCausesText(runs);
  fmt::print("total {}: {} of {} missions reached the goal ({:.1f} %){}\n", label, successes,
             runs.size(), runs.empty() ? 0.0 : 100.0 * successes / runs.size(),
             causes.empty() ? std::string() : "; stuck: " + causes);
}

namespace {
// With a planner: the plan from the start (<stem>_path.csv) and the samples where a
// recovery ran, coloured by kind, as plot terms after the scene's.
std::string PlannerTerms(const std::string& dir, const SimResult& r, const std::string& stem,
                         const std::string& csv) {
  if (!r.metrics.planner) return "";
  std::string terms;
  if (!r.planned_path.empty()) {
    WritePointsCsv(dir + "/" + stem + "_path.csv", r.planned_path);
    terms += fmt::format(
        ", '{0}_path.csv' using 'x_m':'y_m' with lines lw 1 dt 3 lc rgb '#2ca02c' "
        "title 'planned path'",
        stem);
  }
  const auto& n = r.metrics.recoveries;
  if (n[0] + n[1] + n[2] + n[3] > 0)
    terms += fmt::format(
        ", '{0}' using 'x_m':(column('recovery') > 0 ? column('y_m') : NaN):'recovery' with "
        "points pt 7 ps 0.6 lc variable title 'recovery (1 replan {1}, 2 spin {2}, 3 back-up "
        "{3}, 4 wait {4})'",
        csv, n[0], n[1], n[2], n[3]);
  return terms;
}
}  // namespace

std::vector<std::string> WriteRunOutputs(const std::string& dir, const Mission& m,
                                         const SimResult& r, const std::string& raw_stem) {
  const std::string stem = ClaimStem(dir, m, raw_stem);
  const std::string csv = stem + ".csv";
  WriteTrace(dir + "/" + csv, r);
  std::vector<std::string> files = {dir + "/" + stem + "_mission.yaml", dir + "/" + csv};
  const std::string title = fmt::format("{} / {} / {}", m.name, r.controller, r.plant_description);
  const std::string scene = WriteScene(dir, m, stem) + PlannerTerms(dir, r, stem, csv);
  struct Figure {
    std::string name, body;
  };
  const std::vector<Figure> figures = {
      {"trajectory",
       fmt::format(
           "set title '{0}: trajectory (cf. thesis fig. 4.4 / 4.11)' noenhanced\nset xlabel 'x "
           "[m]'\nset ylabel 'y [m]'\n"
           "set size ratio -1\nset key outside bottom center horizontal\n"
           "plot {1}, '{2}' using 'x_m':'y_m' with lines lw 2 lc rgb '#1f77b4' title 'true path', "
           "'{2}' using 'x_nav_m':'y_nav_m' with lines dt 2 lc rgb '#ff7f0e' title 'navigation "
           "estimate'\n",
           title, scene, csv)},
      {"xy_time", fmt::format("set title '{0}: x and y (cf. fig. 4.5 / 4.12)' noenhanced\nset "
                              "xlabel 't [s]'\nset ylabel '[m]'\n"
                              "plot '{1}' using 't_s':'x_m' with lines lw 2 title 'x', '{1}' using "
                              "'t_s':'y_m' with lines lw 2 "
                              "title 'y'\n",
                              title, csv)},
      {"references",
       fmt::format(
           "set multiplot layout 2,1 title '{0}: APF references vs actual (cf. fig. 4.6 / 4.14)' "
           "noenhanced\n"
           "set ylabel 'V [m/s]'\nplot '{1}' using 't_s':'v_ref_m_s' with steps title 'V_d', "
           "'{1}' using 't_s':'v_m_s' with lines lw 2 title 'v (estimate)'\n"
           "set ylabel '{{/Symbol y}} [rad]'\nset xlabel 't [s]'\n"
           "plot '{1}' using 't_s':'psi_ref_rad' with steps title '{{/Symbol y}}_d', "
           "'{1}' using 't_s':'psi_nav_rad' with lines lw 2 title '{{/Symbol y}} (estimate)'\n"
           "unset multiplot\n",
           title, csv)},
      {"plant_io",
       fmt::format(
           "set multiplot layout 2,1 title '{0}: plant input/output (cf. fig. 4.7 / 4.13)' "
           "noenhanced\n"
           "set ylabel 'PWM [us]'\nplot '{1}' using 't_s':'pwm_left_us' with steps title 'PWM_L', "
           "'{1}' using 't_s':'pwm_right_us' with steps title 'PWM_R'\n"
           "set ylabel '{{/Symbol w}} [rad/s]'\nset xlabel 't [s]'\n"
           "plot '{1}' using 't_s':'omega_left_rad_s' with lines title '{{/Symbol w}}_L', "
           "'{1}' using 't_s':'omega_right_rad_s' with lines title '{{/Symbol w}}_R'\n"
           "unset multiplot\n",
           title, csv)},
      {"errors",
       fmt::format("set multiplot layout 2,1 title '{0}: controller errors (cf. fig. 4.8 / 4.15)' "
                   "noenhanced\n"
                   "set ylabel '[m]'\nplot '{1}' using 't_s':'x_e_m' with lines title 'x_e', "
                   "'{1}' using 't_s':'y_e_m' with lines title 'y_e'\n"
                   "set ylabel '[rad]'\nset xlabel 't [s]'\n"
                   "plot '{1}' using 't_s':'psi_e_rad' with lines title '{{/Symbol y}}_e'\nunset "
                   "multiplot\n",
                   title, csv)},
      {"surfaces", fmt::format("set title '{0}: sliding surfaces (cf. fig. 4.9 / 4.16)' "
                               "noenhanced\nset xlabel 't [s]'\n"
                               "plot '{1}' using 't_s':'s1' with lines lw 2 title 's_1', '{1}' "
                               "using 't_s':'s2' with lines lw 2 "
                               "title 's_2'\n",
                               title, csv)},
  };
  for (const Figure& f : figures) {
    const std::string png = stem + "_" + f.name + ".png";
    const std::string script = PlotHeader() + fmt::format("set output '{}'\n", png) + f.body;
    if (RunGnuplot(dir, stem + "_" + f.name + ".gp", script)) files.push_back(dir + "/" + png);
  }
  return files;
}

std::vector<std::string> WriteComparisonPlot(const std::string& dir, const Mission& m,
                                             const std::vector<SimResult>& runs) {
  ClaimStem(dir, m, "compare");
  std::vector<std::string> files = {dir + "/compare_mission.yaml"};
  std::string plot = WriteScene(dir, m, "compare");
  static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b"};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const SimResult& r = runs[i];
    const std::string csv = "compare_" + r.controller + ".csv";
    WriteTrace(dir + "/" + csv, r);
    files.push_back(dir + "/" + csv);
    plot += fmt::format(", '{}' using 'x_m':'y_m' with lines lw 2 lc rgb '{}' title '{} ({})'", csv,
                        kColours[i % std::size(kColours)], r.controller,
                        TerminationName(r.metrics.termination));
  }
  const std::string script =
      PlotHeader() +
      fmt::format(
          "set output 'compare_trajectories.png'\nset title '{}: controllers compared on {} "
          "(cf. thesis fig. 4.10 / 4.17)' noenhanced\nset xlabel 'x [m]'\nset ylabel 'y [m]'\n"
          "set size ratio -1\nset key outside bottom center horizontal\nplot {}\n",
          m.name, runs.empty() ? "" : runs[0].plant_description, plot);
  if (RunGnuplot(dir, "compare_trajectories.gp", script))
    files.push_back(dir + "/compare_trajectories.png");
  return files;
}

}  // namespace ugv::cli
