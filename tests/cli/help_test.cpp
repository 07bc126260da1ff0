// The help of the commands lists what the registries hold: every controller,
// built-in mission and nonlinearity family, so that a new one shows up
// without editing a help string.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cli_util.h"
#include "ugv/control/controller.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/mission_set.h"
#include "ugv/sysid/narx/nonlinearity.h"

namespace {

using ::testing::HasSubstr;
using namespace ugv::testing_cli;

std::string Join(const std::vector<std::string>& names, const std::string& separator) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : separator) + n;
  return s;
}

std::string Help(const std::string& command) {
  const Result r = RunUgv("help " + command);
  EXPECT_EQ(r.status, 0) << command << ": " << r.err;
  return r.out;
}

TEST(Help, SimulationCommandsListEveryControllerAndMission) {
  const std::string controllers = Join(ugv::ControllerNames(), " | ");
  std::string sets;
  for (const auto& e : ugv::MissionSets()) sets += " | " + e.syntax;
  for (const std::string command : {"simulate", "compare", "montecarlo", "sitl"}) {
    // sitl flies one mission; the others also take a set.
    const std::string missions =
        Join(ugv::BuiltinMissionNames(), " | ") + (command == "sitl" ? "" : sets) + " | FILE.yaml";
    const std::string help = Help(command);
    EXPECT_THAT(help, HasSubstr(controllers)) << command;
    EXPECT_THAT(help, HasSubstr(missions)) << command;
    for (const auto& name : ugv::ControllerNames()) EXPECT_THAT(help, HasSubstr(name)) << command;
    for (const auto& name : ugv::BuiltinMissionNames())
      EXPECT_THAT(help, HasSubstr(name)) << command;
  }
  EXPECT_THAT(Help("replay-controller"), HasSubstr(controllers));
}

TEST(Help, IdentifyListsEveryNonlinearity) {
  const std::string help = Help("identify");
  EXPECT_THAT(help, HasSubstr(ugv::NonlinearityTypeList()));
  for (const auto type : ugv::AllNonlinearityTypes())
    EXPECT_THAT(help, HasSubstr(ugv::ToString(type)));
}

TEST(Help, SharedOptionsKeepTheirNamesAndDefaults) {
  const std::string simulate = Help("simulate");
  for (const char* flag :
       {"--mission", "--controller", "--plant", "--seed", "--out", "--json", "--strict"})
    EXPECT_THAT(simulate, HasSubstr(flag));
  EXPECT_THAT(Help("compare"), HasSubstr("smc,pid"));  // the default of --controllers
  const std::string sitl = Help("sitl");
  EXPECT_THAT(sitl, HasSubstr("real"));  // the default mission
  // sitl's --plant is the plant of the simulation it is compared with.
  EXPECT_THAT(sitl, HasSubstr("Plant of the simulation the SITL run is compared with"));
  const std::string montecarlo = Help("montecarlo");
  for (const char* flag : {"--runs", "--uncertainty", "--plant", "--threads"})
    EXPECT_THAT(montecarlo, HasSubstr(flag));
}

TEST(Help, TuneListsEveryParameterTable) {
  // Generated from the tables: one line per parameter with unit, default, range and the
  // default tuning bounds, for every registered controller and the APF.
  const std::string help = Help("tune");
  for (const ugv::ControllerEntry& e : ugv::RegisteredControllers()) {
    EXPECT_THAT(help, HasSubstr(e.name + " (" + e.summary + "):")) << e.name;
    for (const std::string& name : e.parameters->Names())
      EXPECT_THAT(help, ::testing::ContainsRegex("\n  " + name + " ")) << e.name << " " << name;
  }
  EXPECT_THAT(help, ::testing::ContainsRegex("\n  q1 +1/s +0.9 +> 0 +\\[0.05, 5\\] log +"
                                             "proportional reaching gain of s1"));
  EXPECT_THAT(help, ::testing::ContainsRegex("\n  turn_enter_rad +rad +1 +<= pi +- +"));
  EXPECT_THAT(help, HasSubstr("and turn_enter_rad > turn_exit_rad"));
  EXPECT_THAT(help, HasSubstr("apf (APF guidance):"));
  EXPECT_THAT(help, ::testing::ContainsRegex("\n  min_distance_m +m +0.02 +> 0 +- +"));
  EXPECT_THAT(Help("simulate"), HasSubstr("Each controller's parameters: ugv tune --help"));
}

}  // namespace
