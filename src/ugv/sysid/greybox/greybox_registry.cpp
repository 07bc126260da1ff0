#include "ugv/sysid/greybox/greybox_registry.h"

#include <fmt/format.h>

#include <set>

#include "ugv/core/error.h"
#include "ugv/core/registry.h"
#include "ugv/sysid/greybox/cascaded_tanks.h"
#include "ugv/sysid/greybox/devastator.h"
#include "ugv/sysid/greybox/hybrid.h"
#include "ugv/sysid/greybox/motor_position.h"
#include "ugv/sysid/greybox/motor_speed.h"

namespace ugv {
namespace {

struct GreyboxTraits {
  using Entry = std::shared_ptr<const GreyboxStructure>;
  static constexpr const char* kWhat = "grey-box structure";
  static std::string NameOf(const Entry& e) { return e->name(); }
  // The built-in structures, in the order help texts list them: one line each.
  static std::vector<Entry> BuiltIn() {
    return {DevastatorTracksStructure(), CascadedTanksStructure(), MotorPositionStructure(),
            MotorSpeedStructure()};
  }
  static void Check(const Entry& s) {
    UGV_DEMAND(s != nullptr);
    const std::string name = s->name();
    std::set<std::string> seen;
    for (const auto& p : s->parameters())
      if (p.name.empty() || !seen.insert(p.name).second)
        throw InputError(fmt::format(
            "grey-box structure '{}': parameter name '{}' is empty or repeated", name, p.name));
    const auto max = static_cast<std::size_t>(kGreyboxMaxStates);
    if (s->states().empty() || s->states().size() > max || s->outputs().empty() ||
        s->outputs().size() > max || s->inputs().size() > max)
      throw InputError(fmt::format(
          "grey-box structure '{}': needs 1 .. {} states and outputs and at most {} inputs", name,
          kGreyboxMaxStates, kGreyboxMaxStates));
  }
};
using GreyboxRegistry = Registry<GreyboxTraits>;

}  // namespace

void RegisterGreyboxStructure(std::shared_ptr<const GreyboxStructure> structure) {
  GreyboxRegistry::Get().Add(std::move(structure));
}

std::shared_ptr<const GreyboxStructure> FindGreyboxStructure(std::string_view name) {
  if (auto s = GreyboxRegistry::Get().Find(name)) return *s;
  std::string base;
  int units = 0;
  if (!ParseHybridName(name, &base, &units) || units < 1 || units > kHybridMaxUnits) return nullptr;
  auto b = GreyboxRegistry::Get().Find(base);
  return b ? HybridStructure(*b, units, std::string(name)) : nullptr;
}

std::shared_ptr<const GreyboxStructure> GreyboxStructureNamed(std::string_view name,
                                                              const std::string& where) {
  if (auto s = GreyboxRegistry::Get().Find(name)) return *s;
  std::string base;
  int units = 0;
  if (ParseHybridName(name, &base, &units))
    return HybridStructure(GreyboxRegistry::Get().Named(base, where), units, where);
  return GreyboxRegistry::Get().Named(name, where);
}

std::vector<std::shared_ptr<const GreyboxStructure>> GreyboxStructures() {
  return GreyboxRegistry::Get().All();
}

std::string GreyboxStructureList() { return GreyboxRegistry::Get().NameList(); }

}  // namespace ugv
