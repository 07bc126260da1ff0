// Global navigation on the deployed stack (docs/sitl.md, "Maps and the planner"): the
// companion plans on the inflated grid from its EKF estimate, follows the carrot with the
// APF, checks progress and runs the recoveries, with ugv-firmware on the twin, through
// `ugv sitl`. The missions run faster than real time (--time-scale), so each test takes
// 7-13 s of wall time.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / (name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

nlohmann::json RunSitl(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string(UGV_BIN_DIR) + "/ugv sitl --json --no-plots --out " +
                          (dir / "out").string() + " " + args + " > " + (dir / "stdout").string() +
                          " 2> " + (dir / "stderr").string();
  std::system(cmd.c_str());
  std::ifstream in(dir / "stdout");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "no JSON from `" << cmd << "`: " << e.what();
  }
  return j;
}

// The recovery column of the companion's trace, each run of one kind once, in order.
std::vector<int> RecoveriesInTrace(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  int column = -1, index = 0;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ','); ++index)
    if (name == "recovery") column = index;
  EXPECT_GE(column, 0) << "no recovery column in " << csv;
  std::vector<int> kinds;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (int i = 0; i <= column; ++i) std::getline(row, cell, ',');
    const int kind = std::stoi(cell);
    if (kind != 0 && (kinds.empty() || kinds.back() != kind)) kinds.push_back(kind);
  }
  return kinds;
}

void ExpectReachedWithoutCollision(const nlohmann::json& j, double min_clearance_m) {
  ASSERT_TRUE(j.contains("termination")) << j.dump();
  EXPECT_EQ(j["termination"], "goal") << j.dump();
  // The goal test runs on the EKF's estimate (tolerance 0.1 m): the true pose ends within
  // the tolerance plus the estimate's error, below 0.15 m here (0.06-0.09 m measured on
  // the maze's 17 m).
  EXPECT_LT(j["final_distance_m"].get<double>(), 0.25) << j.dump();
  EXPECT_EQ(j["planner"], "grid") << j.dump();
  ASSERT_TRUE(j["min_clearance_m"].is_number()) << j.dump();
  // Collisions end the mission (clearance < collision_radius_m = 0.16 m); the planner
  // keeps about 0.5 m where it can.
  EXPECT_GT(j["min_clearance_m"].get<double>(), min_clearance_m) << j.dump();
  EXPECT_LT(j["ekf_max_position_error_m"].get<double>(), 0.15) << j.dump();
  EXPECT_TRUE(j["firmware_stopped_cleanly"].get<bool>());
}

TEST(SitlNavigation, UTrapReachedWithThePlannerAtFourTimesRealTime) {
  // The APF alone stops in the U in simulation (docs/navigation.md); with the planner the
  // companion drives around it. Measured: goal after 34.3 s of mission time, 11 s wall.
  const fs::path dir = Scratch("sitl_u_trap");
  const nlohmann::json j = RunSitl("--mission u-trap --controller smc-robust --time-scale 4", dir);
  ExpectReachedWithoutCollision(j, 0.35);
  EXPECT_GT(j["planned_length_m"].get<double>(), 7.0) << j.dump();  // around the U, not through
  EXPECT_LT(j["time_to_goal_s"].get<double>(), 60.0) << j.dump();
}

TEST(SitlNavigation, MazeReachedWithThePlannerAtFourTimesRealTime) {
  // The map data/maps/maze.yaml: a 17 m route through three walls (76 s of mission time,
  // 21 s wall at 4 times real time; at 6 and 8 times a loaded machine's delays spread the
  // EKF error to 0.2 m: docs/sitl.md).
  const fs::path dir = Scratch("sitl_maze");
  const nlohmann::json j = RunSitl("--mission maze --controller smc-robust --time-scale 4", dir);
  ExpectReachedWithoutCollision(j, 0.2);  // 0.275-0.279 m measured
  EXPECT_GT(j["path_length_m"].get<double>(), 15.0) << j.dump();
  EXPECT_TRUE(fs::exists(dir / "out" / "companion_path.csv"));
}

TEST(SitlNavigation, AnEnclosedRobotRunsEachRecoveryOnceAndStopsWithNoPath) {
  // A closed ring of 16 obstacles around the start: no path; the companion runs replan,
  // spin, back-up and wait once each (max_recoveries_each: 1), then stops "no-path".
  const fs::path dir = Scratch("sitl_boxed_in");
  std::ofstream yaml(dir / "boxed_in.yaml");
  yaml << "version: 1\nname: boxed-in\nstart: {x_m: 0, y_m: 0, psi_rad: 0}\n"
          "goal: {x_m: 3, y_m: 0}\ntimeout_s: 300\nplanner: grid\n"
          "navigation: {max_recoveries_each: 1}\nobstacles:\n";
  for (int k = 0; k < 16; ++k) {
    const double a = 2.0 * M_PI * k / 16;
    yaml << "  - {x_m: " << 0.9 * std::cos(a) << ", y_m: " << 0.9 * std::sin(a)
         << ", radius_m: 0.2}\n";
  }
  yaml.close();
  const nlohmann::json j = RunSitl(
      "--mission " + (dir / "boxed_in.yaml").string() + " --controller smc-robust --time-scale 4",
      dir);
  ASSERT_TRUE(j.contains("termination")) << j.dump();
  EXPECT_EQ(j["termination"], "stuck") << j.dump();
  ASSERT_TRUE(j["stop_reason"].is_object()) << j.dump();
  EXPECT_EQ(j["stop_reason"]["cause"], "no-path") << j.dump();
  const std::string text = j["stop_reason"]["text"];
  EXPECT_NE(text.find("no path from"), std::string::npos) << text;
  EXPECT_NE(text.find("recoveries run: replan 1, spin 1, back-up 1, wait 1 (at most 1 each)"),
            std::string::npos)
      << text;
  EXPECT_EQ(j["message"], text);
  for (const char* kind : {"replan", "spin", "back-up", "wait"})
    EXPECT_EQ(j["recoveries"][kind], 1) << kind << ": " << j.dump();
  // The trace says which recovery ran: spin (2), back-up (3), wait (4); replan is instant.
  EXPECT_EQ(RecoveriesInTrace(dir / "out" / "companion.csv"), (std::vector<int>{2, 3, 4}));
  EXPECT_GT(j["min_clearance_m"].get<double>(), 0.16) << j.dump();
}

}  // namespace
