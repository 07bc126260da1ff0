#include "ugv/sim/mission_set.h"

#include <sstream>

#include "ugv/core/error.h"

namespace ugv {

std::vector<Mission> ResolveMissionSet(const std::string& spec) {
  std::vector<Mission> out;
  std::stringstream ss(spec);
  for (std::string item; std::getline(ss, item, ',');) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    out.push_back(ResolveMission(item.substr(b, e - b + 1)));
  }
  if (out.empty()) throw InputError("mission set '" + spec + "': no mission named");
  return out;
}

}  // namespace ugv
