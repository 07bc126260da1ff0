#include "ugv/sysid/narx/nonlinearity_kind.h"

#include <fmt/format.h>

#include <memory>
#include <ostream>

#include "ugv/core/error.h"
#include "ugv/core/registry.h"
#include "ugv/sysid/narx/sigmoidnet.h"
#include "ugv/sysid/narx/wavenet.h"
#include "ugv/sysid/polynomial/polynomial.h"

namespace ugv {

// A registered family: its name (stable: NonlinearityType views it) and the family.
struct NonlinearityEntry {
  std::string name;
  std::shared_ptr<const NonlinearityKind> kind;
};

class NonlinearityRegistry {
 public:
  struct Traits {
    using Entry = std::shared_ptr<const NonlinearityEntry>;
    static constexpr const char* kWhat = "nonlinearity";
    static std::string NameOf(const Entry& e) { return e->name; }
    static void Check(const Entry& e) { UGV_DEMAND(e != nullptr && e->kind != nullptr); }
    // The built-in families, in the order help texts list them: one line
    // each (and the #include of the family's header above).
    static std::vector<Entry> BuiltIn() {
      return {Static(WaveletNetworkKind()), Static(SigmoidNetworkKind()), Static(LinearMapKind()),
              Static(PolynomialMapKind())};
    }
    static Entry Static(const NonlinearityKind& kind) {
      // The built-in families are function-local statics: not owned here.
      return Make(std::shared_ptr<const NonlinearityKind>(&kind, [](const NonlinearityKind*) {}));
    }
    static Entry Make(std::shared_ptr<const NonlinearityKind> kind) {
      auto e = std::make_shared<NonlinearityEntry>();
      e->name = kind->name();
      e->kind = std::move(kind);
      return e;
    }
  };
  using Entries = Registry<Traits>;

  static NonlinearityType TypeOf(const NonlinearityEntry& e) { return NonlinearityType(e.name); }
};

namespace {

using Entries = NonlinearityRegistry::Entries;

}  // namespace

void RegisterNonlinearity(std::unique_ptr<NonlinearityKind> kind) {
  UGV_DEMAND(kind != nullptr);
  Entries::Get().Add(NonlinearityRegistry::Traits::Make(std::move(kind)));
}

const NonlinearityKind* FindNonlinearityKind(std::string_view name) {
  const auto e = Entries::Get().Find(name);
  return e ? (*e)->kind.get() : nullptr;
}

const NonlinearityKind& KindOf(NonlinearityType t) {
  const NonlinearityKind* k = FindNonlinearityKind(t.name());
  UGV_DEMAND(k != nullptr);  // a NonlinearityType always names a registered family
  return *k;
}

NonlinearityType NonlinearityType::Named(std::string_view name, const std::string& where) {
  if (const auto e = Entries::Get().Find(name)) return NonlinearityRegistry::TypeOf(**e);
  throw InputError(fmt::format("{}: '{}' is not one of {}", where, name, NonlinearityTypeList()));
}

std::ostream& operator<<(std::ostream& os, NonlinearityType t) { return os << t.name(); }

std::vector<NonlinearityType> AllNonlinearityTypes() {
  std::vector<NonlinearityType> out;
  for (const auto& e : Entries::Get().All()) out.push_back(NonlinearityRegistry::TypeOf(*e));
  return out;
}

NonlinearityType ParseNonlinearityType(const std::string& text, const std::string& where) {
  return NonlinearityType::Named(text, where);
}

std::string ToString(NonlinearityType t) { return std::string(t.name()); }

std::string NonlinearityTypeList() {
  std::string s;
  for (NonlinearityType t : AllNonlinearityTypes()) s += (s.empty() ? "" : ", ") + ToString(t);
  return s;
}

std::unique_ptr<Nonlinearity> NonlinearityFromJson(const nlohmann::json& j,
                                                   const std::string& where) {
  const auto& type_field = JsonField(j, "type", where);
  if (!type_field.is_string()) throw InputError(fmt::format("{}.type: must be a string", where));
  const std::string type = type_field.get<std::string>();
  const NonlinearityKind* kind = FindNonlinearityKind(type);
  if (kind == nullptr)
    throw InputError(fmt::format("{}.type: unknown nonlinearity '{}' ({})", where, type,
                                 NonlinearityTypeList()));
  std::unique_ptr<Nonlinearity> map = kind->FromJson(j, where);
  UGV_DEMAND(map != nullptr && map->type() == type);
  return map;
}

}  // namespace ugv
