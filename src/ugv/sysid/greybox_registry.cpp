#include "ugv/sysid/greybox_registry.h"

#include <fmt/format.h>

#include <mutex>
#include <set>

#include "ugv/core/error.h"
#include "ugv/sysid/greybox_cascaded_tanks.h"
#include "ugv/sysid/greybox_devastator.h"

namespace ugv {
namespace {

class GreyboxRegistry {
 public:
  static GreyboxRegistry& Get() {
    static GreyboxRegistry r;
    return r;
  }
  void Add(std::shared_ptr<const GreyboxStructure> s) {
    std::lock_guard<std::mutex> lock(mutex_);
    AddLocked(std::move(s));
  }
  std::shared_ptr<const GreyboxStructure> Find(std::string_view name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& s : entries_)
      if (s->name() == name) return s;
    return nullptr;
  }
  std::vector<std::shared_ptr<const GreyboxStructure>> All() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_;
  }

 private:
  // The built-in structures: an explicit list (self-registering objects in
  // the static ugv_core library would be dropped by the linker).
  GreyboxRegistry() {
    AddLocked(DevastatorTracksStructure());
    AddLocked(CascadedTanksStructure());
  }

  void AddLocked(std::shared_ptr<const GreyboxStructure> s) {
    UGV_DEMAND(s != nullptr);
    const std::string name = s->name();
    if (name.empty()) throw InputError("a grey-box structure needs a name");
    for (const auto& e : entries_)
      if (e->name() == name)
        throw InputError(fmt::format("grey-box structure '{}' is already registered", name));
    std::set<std::string> seen;
    for (const auto& p : s->parameters())
      if (p.name.empty() || !seen.insert(p.name).second)
        throw InputError(fmt::format("grey-box structure '{}': parameter name '{}' is empty or "
                                     "repeated",
                                     name, p.name));
    if (s->states().empty() || s->states().size() > static_cast<std::size_t>(kGreyboxMaxStates) ||
        s->outputs().empty() || s->outputs().size() > static_cast<std::size_t>(kGreyboxMaxStates) ||
        s->inputs().size() > static_cast<std::size_t>(kGreyboxMaxStates))
      throw InputError(fmt::format("grey-box structure '{}': needs 1 .. {} states and outputs and "
                                   "at most {} inputs",
                                   name, kGreyboxMaxStates, kGreyboxMaxStates));
    entries_.push_back(std::move(s));
  }

  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const GreyboxStructure>> entries_;
};

}  // namespace

void RegisterGreyboxStructure(std::shared_ptr<const GreyboxStructure> structure) {
  GreyboxRegistry::Get().Add(std::move(structure));
}

std::shared_ptr<const GreyboxStructure> FindGreyboxStructure(std::string_view name) {
  return GreyboxRegistry::Get().Find(name);
}

std::shared_ptr<const GreyboxStructure> GreyboxStructureNamed(std::string_view name,
                                                              const std::string& where) {
  if (auto s = FindGreyboxStructure(name)) return s;
  throw InputError(fmt::format("{}: '{}' is not a grey-box structure ({})", where, name,
                               GreyboxStructureList()));
}

std::vector<std::shared_ptr<const GreyboxStructure>> GreyboxStructures() {
  return GreyboxRegistry::Get().All();
}

std::string GreyboxStructureList() {
  std::string s;
  for (const auto& e : GreyboxStructures()) s += (s.empty() ? "" : ", ") + e->name();
  return s;
}

}  // namespace ugv
