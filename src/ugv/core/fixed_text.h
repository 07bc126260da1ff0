#pragma once
// A short text in a fixed buffer: for messages built where the heap must not be
// used (the firmware's tasks after start-up, docs/firmware.md). Formatting and
// appending truncate at the capacity instead of allocating.

#include <fmt/format.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <string_view>
#include <utility>

namespace ugv {

template <std::size_t N>
class FixedText {
 public:
  static constexpr std::size_t kCapacity = N;
  FixedText() = default;
  FixedText(std::string_view s) {
    Assign(s);
  }  // NOLINT(google-explicit-constructor): like a string
  FixedText& operator=(std::string_view s) {
    Assign(s);
    return *this;
  }
  void Assign(std::string_view s) {
    size_ = std::min(s.size(), N);
    std::memcpy(buf_, s.data(), size_);
  }
  void Append(std::string_view s) {
    const std::size_t n = std::min(s.size(), N - size_);
    std::memcpy(buf_ + size_, s.data(), n);
    size_ += n;
  }
  /// Replaces the text with the formatted one (truncated at the capacity).
  template <class... Args>
  FixedText& Format(fmt::format_string<Args...> f, Args&&... args) {
    size_ = 0;
    return AppendFormat(f, std::forward<Args>(args)...);
  }
  template <class... Args>
  FixedText& AppendFormat(fmt::format_string<Args...> f, Args&&... args) {
    const auto r = fmt::format_to_n(buf_ + size_, N - size_, f, std::forward<Args>(args)...);
    size_ += std::min(r.size, N - size_);
    return *this;
  }
  void clear() { size_ = 0; }
  std::string_view view() const { return {buf_, size_}; }
  operator std::string_view() const { return view(); }  // NOLINT(google-explicit-constructor)
  bool empty() const { return size_ == 0; }
  std::size_t size() const { return size_; }
  std::size_t find(std::string_view s) const { return view().find(s); }

 private:
  char buf_[N]{};
  std::size_t size_ = 0;
};

}  // namespace ugv
