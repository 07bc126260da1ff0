// The ugv-companion program as a user runs it: the command-line contract (one
// error line and exit 1 for a bad option, 0 for help and version) and its JSON
// report when the firmware never answers (nothing measured: null, not 0).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Result RunCompanion(const std::string& args) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ugv_companion_cli_" + std::to_string(getpid()));
  fs::create_directories(dir);
  // A companion that runs instead of refusing is killed after 30 s (status 137).
  const std::string cmd = "timeout -s KILL 30 " + std::string(UGV_BIN_DIR) + "/ugv-companion " +
                          args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string() +
                          " </dev/null";
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, Slurp(dir / "out"), Slurp(dir / "err")};
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

void ExpectOneLineError(const std::string& args, const std::string& expected) {
  const Result r = RunCompanion(args);
  EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
  EXPECT_EQ(Lines(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("ugv-companion: error: ", 0), 0u) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\n" << r.err;
  EXPECT_EQ(r.out, "") << args;
}

TEST(CompanionApp, BadOptionsGiveOneLineErrorsAndExitOne) {
  ExpectOneLineError("--bogus", "--bogus");
  ExpectOneLineError("--mission", "--mission");
  ExpectOneLineError("--mission no_such_mission", "no_such_mission");
  ExpectOneLineError("--controller nope", "nope");
  ExpectOneLineError("--udp-local nonsense", "--udp-local: 'nonsense' is not HOST:PORT");
  for (const char* v : {"nan", "inf", "-inf", "1e999"}) {
    ExpectOneLineError(std::string("--link-wait=") + v,
                       "--link-wait: '" + std::string(v) + "' is not");
  }
  for (const char* v : {"0", "-1", "0.05", "601"}) {
    ExpectOneLineError(std::string("--link-wait=") + v,
                       "--link-wait: " + std::string(v) + " is out of range (0.1 to 600 s)");
  }
  ExpectOneLineError("--link-wait abc", "--link-wait: 'abc' is not a number");
}

TEST(CompanionApp, BadNavigationOptionsNameTheFlagOrTheKeyAndLine) {
  ExpectOneLineError("--planner astar", "--planner 'astar': not one of grid, none");
  ExpectOneLineError("--map /nonexistent/map.yaml", "--map /nonexistent/map.yaml: no such file");
  ExpectOneLineError("--time-scale 0.5", "--time-scale 0.5 must be in [1, 64]");
  ExpectOneLineError("--mission any-heading", "--mission any-heading: a set of 16 missions");
  // A map that leaves the mission impossible: the real mission's goal is on a maze wall.
  const std::string maze = std::string(UGV_SOURCE_DIR) + "/data/maps/maze.yaml";
  ExpectOneLineError("--mission real --map " + maze,
                     "--map " + maze + ": mission real: the goal (1, -1) is inside the map");
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ugv_companion_nav_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "planner.yaml") << "version: 1\nname: p\nstart: {x_m: 0, y_m: 0}\n"
                                         "goal: {x_m: 1, y_m: 0}\nplanner: astar\n";
  ExpectOneLineError("--mission " + (dir / "planner.yaml").string(),
                     "planner.yaml (line 5): planner 'astar' is not one of grid, none");
  std::ofstream(dir / "bad_map.yaml") << "image: maze.pgm\nresolution: 0.05\n"
                                         "origin: [0, 0, 0]\nnegate: 2\n";
  ExpectOneLineError("--map " + (dir / "bad_map.yaml").string(),
                     "bad_map.yaml (line 4): negate = '2' must be 0 or 1");
}

TEST(CompanionApp, VersionAndHelpExitZero) {
  const Result v = RunCompanion("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_EQ(v.out, std::string("ugv-companion ") + UGV_VERSION + "\n");
  EXPECT_EQ(v.err, "");
  const Result h = RunCompanion("--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("--link-wait"), std::string::npos) << h.out;
  EXPECT_EQ(h.err, "");
}

TEST(CompanionApp, NoLinkReportsUnmeasuredMetricsAsNull) {
  // Nobody listens on the discard port: the firmware never answers.
  const Result r =
      RunCompanion("--json --link-wait 0.3 --udp-local 127.0.0.1:0 --udp-remote 127.0.0.1:9");
  EXPECT_EQ(r.status, 3) << r.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_EQ(j["termination"], "no-link");
  EXPECT_FALSE(j["success"].get<bool>());
  for (const char* key :
       {"final_distance_m", "time_to_goal_s", "elapsed_s", "path_length_m", "max_abs_cross_track_m",
        "rms_cross_track_m", "min_clearance_m", "saturation_fraction", "command_total_variation",
        "control_effort_s", "true_goal_reached", "ekf_rms_position_error_m",
        "ekf_max_position_error_m"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j[key].is_null()) << key << " = " << j[key].dump();
  }
  EXPECT_EQ(j["steps"], 0);
}

}  // namespace
