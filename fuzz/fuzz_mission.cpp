// Fuzz target: the mission YAML reader (LoadMission: strict keys, numbers,
// obstacles, APF / stuck parameters, per-controller settings, validation,
// which builds every named controller). The input is the file.
// Strict mode (fuzz_util.h) also checks that a loaded mission written back by
// MissionToYaml loads again to the same text.

#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ugv/sim/mission.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = ugv::fuzz::WriteScratch("mission.yaml", data, size);
  ugv::Mission m;
  if (!ugv::fuzz::Expect("LoadMission", [&] { m = ugv::LoadMission(path); })) return 0;
  if (ugv::fuzz::Strict()) {
    const std::string yaml = ugv::MissionToYaml(m);
    const std::string again = ugv::fuzz::WriteScratch("mission_again.yaml", yaml);
    ugv::Mission back;
    const bool ok =
        ugv::fuzz::Expect("LoadMission(MissionToYaml)", [&] { back = ugv::LoadMission(again); });
    ugv::fuzz::StrictCheck(ok, "MissionToYaml output does not load");
    back.name = m.name;  // a file name stem when the text has no name
    ugv::fuzz::StrictCheck(!ok || ugv::MissionToYaml(back) == yaml,
                           "MissionToYaml round trip differs");
  }
  return 0;
}
