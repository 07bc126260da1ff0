#include "ugv/control/controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "ugv/control/pid.h"
#include "ugv/control/smc.h"
#include "ugv/control/smc_robust.h"
#include "ugv/core/error.h"

namespace ugv {

namespace {

class ControllerRegistry {
 public:
  static ControllerRegistry& Get() {
    static ControllerRegistry registry;
    return registry;
  }

  void Add(ControllerEntry e) {
    std::lock_guard<std::mutex> lock(mutex_);
    AddLocked(std::move(e));
  }

  std::vector<ControllerEntry> Entries() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_;
  }

 private:
  ControllerRegistry() {
    // The built-in controllers, in the order help texts list them: one line
    // each (every entry is defined in its controller's own files).
    AddLocked(SmcControllerEntry());
    AddLocked(SmcListingControllerEntry());
    AddLocked(PidControllerEntry());
    AddLocked(SmcRobustControllerEntry());
  }

  void AddLocked(ControllerEntry e) {
    if (e.name.empty()) throw InputError("a controller needs a name");
    if (!e.make) throw InputError(fmt::format("controller '{}': no way to make it", e.name));
    for (const auto& x : entries_)
      if (x.name == e.name)
        throw InputError(fmt::format("controller '{}' is already registered", e.name));
    entries_.push_back(std::move(e));
  }

  mutable std::mutex mutex_;
  std::vector<ControllerEntry> entries_;
};

}  // namespace

std::unique_ptr<Controller> MakeController(const std::string& name,
                                           const ControllerSettings& settings,
                                           double sample_time_s) {
  std::unique_ptr<Controller> c;
  for (const ControllerEntry& e : ControllerRegistry::Get().Entries())
    if (e.name == name) {
      c = e.make(sample_time_s);
      UGV_DEMAND(c != nullptr && c->Name() == name);
      break;
    }
  if (c == nullptr) {
    std::string known;
    for (const auto& n : ControllerNames()) known += (known.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("unknown controller '{}' (known: {})", name, known));
  }
  if (!settings.empty()) c->Configure(settings);
  return c;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : ControllerRegistry::Get().Entries()) names.push_back(e.name);
  return names;
}

std::vector<ControllerEntry> RegisteredControllers() { return ControllerRegistry::Get().Entries(); }

void RegisterController(ControllerEntry entry) { ControllerRegistry::Get().Add(std::move(entry)); }

namespace detail {

void ApplySettings(const ControllerSettings& settings, const SettingField* fields,
                   std::size_t count, const std::string& who) {
  for (const auto& [key, value] : settings) {
    const std::string& name = key;  // clang 14 cannot capture a structured binding
    const SettingField* f =
        std::find_if(fields, fields + count, [&](const SettingField& x) { return name == x.name; });
    if (f == fields + count) {
      std::string known;
      for (std::size_t i = 0; i < count; ++i)
        known += (i ? ", " : "") + std::string(fields[i].name);
      throw InputError(fmt::format("{}: unknown setting '{}' (known: {})", who, key, known));
    }
    if (!std::isfinite(value))
      throw InputError(fmt::format("{}: setting '{}' must be finite", who, key));
    *f->value = value;
  }
}

ControllerSettings ReadSettings(const SettingField* fields, std::size_t count) {
  ControllerSettings out;
  for (std::size_t i = 0; i < count; ++i) out[fields[i].name] = *fields[i].value;
  return out;
}

}  // namespace detail
}  // namespace ugv
