#pragma once
// A registry of named entries (controllers, nonlinearities, grey-box
// structures, model families): the built-in entries in an explicit list, more
// added at start-up, looked up by name, listed in registration order.
//
//   struct ShapeTraits {
//     using Entry = std::shared_ptr<const Shape>;
//     static constexpr const char* kWhat = "shape";            // for messages
//     static std::string NameOf(const Entry& e) { return e->name(); }
//     static void Check(const Entry& e, const std::vector<Entry>& registered) {}  // throws
//     static std::vector<Entry> BuiltIn();                     // the explicit list
//   };
//   Registry<ShapeTraits>::Get().Add(entry);
//   Registry<ShapeTraits>::Get().Named("box", "--shape");
//
// The built-in entries are an explicit list because self-registering objects
// in a static library are dropped by the linker. Register at start-up: the
// registry is thread-safe, but an entry added while others look names up is
// seen by some of them only.

#include <fmt/format.h>

#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ugv/core/error.h"

namespace ugv {

template <class Traits>
class Registry {
 public:
  using Entry = typename Traits::Entry;

  static Registry& Get() {
    static Registry registry;
    return registry;
  }

  /// Throws InputError for an empty name, a name already registered, or what
  /// Traits::Check (given the entry, optionally also the entries so far) refuses.
  void Add(Entry entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    AddLocked(std::move(entry));
  }

  /// The entry called `name`, if any.
  std::optional<Entry> Find(std::string_view name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Entry& e : entries_)
      if (Traits::NameOf(e) == name) return e;
    return std::nullopt;
  }

  /// The entry called `name`; throws InputError naming `where` and the
  /// registered names otherwise.
  Entry Named(std::string_view name, const std::string& where) const {
    if (auto e = Find(name)) return *e;
    throw InputError(
        fmt::format("{}: '{}' is not a {} ({})", where, name, Traits::kWhat, NameList()));
  }

  /// Every entry, in registration order.
  std::vector<Entry> All() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_;
  }

  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Entry& e : All()) names.push_back(Traits::NameOf(e));
    return names;
  }

  /// "a, b, c".
  std::string NameList(const char* separator = ", ") const {
    std::string s;
    for (const std::string& n : Names()) s += (s.empty() ? "" : separator) + n;
    return s;
  }

 private:
  Registry() {
    for (Entry& e : Traits::BuiltIn()) AddLocked(std::move(e));
  }

  void AddLocked(Entry e) {
    const std::string name = Traits::NameOf(e);
    if (name.empty()) throw InputError(fmt::format("a {} needs a name", Traits::kWhat));
    for (const Entry& x : entries_)
      if (Traits::NameOf(x) == name)
        throw InputError(fmt::format("{} '{}' is already registered", Traits::kWhat, name));
    // Check sees the entries registered so far (the registry itself is not
    // usable from there while it builds its built-in list).
    if constexpr (requires { Traits::Check(e, entries_); })
      Traits::Check(e, entries_);
    else
      Traits::Check(e);
    entries_.push_back(std::move(e));
  }

  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

}  // namespace ugv
