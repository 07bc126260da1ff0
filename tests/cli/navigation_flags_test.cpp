// --planner and --map on simulate, compare, montecarlo and tune (docs/navigation.md):
// the planner's report keys, one-line errors naming the flag.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "cli_util.h"

namespace {

using ::testing::HasSubstr;
using namespace ugv::testing_cli;

TEST(NavigationFlags, SimulateReportsThePlanAndTheRecoveries) {
  const auto r = RunUgv("simulate --mission u-trap --controller pid --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"planner\":\"grid\""));
  EXPECT_THAT(r.out,
              HasSubstr("\"recoveries\":{\"back-up\":0,\"replan\":0,\"spin\":0,\"wait\":0}"));
  EXPECT_THAT(r.out, HasSubstr("\"termination\":\"goal\""));
  // --planner none: the APF alone, which the U stops.
  const auto none = RunUgv("simulate --mission u-trap --controller pid --planner none --strict");
  EXPECT_EQ(none.status, 3) << none.err;
  EXPECT_THAT(none.out, ::testing::Not(HasSubstr("recoveries")));
}

TEST(NavigationFlags, BadPlannerAndMapAreOneLineErrors) {
  const auto planner = RunUgv("simulate --mission obstacles --planner rrt");
  EXPECT_EQ(planner.status, 2);
  EXPECT_THAT(planner.err, HasSubstr("--planner"));
  const auto missing = RunUgv("simulate --mission obstacles --map /nonexistent/map.yaml");
  EXPECT_EQ(missing.status, 1);
  EXPECT_THAT(missing.err, HasSubstr("--map /nonexistent/map.yaml: no such file"));
  EXPECT_EQ(Lines(missing.err), 1);
  // On the maze map the goal (1, 0) of obstacle-free is on wall A: refused before any run.
  const auto maze = RunUgv("simulate --mission obstacle-free --controller pid --map " +
                           std::string(UGV_SOURCE_DIR) + "/data/maps/maze.yaml");
  EXPECT_EQ(maze.status, 1);
  EXPECT_THAT(maze.err, HasSubstr("--map"));
  EXPECT_THAT(maze.err, HasSubstr("the goal (1, 0) is inside the map"));
  EXPECT_EQ(Lines(maze.err), 1);
}

}  // namespace
