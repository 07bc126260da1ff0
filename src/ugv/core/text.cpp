#include "ugv/core/text.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ugv/core/error.h"

namespace ugv {
namespace {

// Whole-string conversion: std::stoi / std::stod stop at the first character
// they cannot read; `used` tells whether anything was left.
template <typename T, typename Convert>
bool ReadWhole(const std::string& item, Convert convert, T* out) {
  std::size_t used = 0;
  try {
    *out = convert(item, &used);
  } catch (const std::exception&) {
    return false;
  }
  return !item.empty() && used == item.size();
}

bool ReadInt(const std::string& s, int* v) {
  return ReadWhole<int>(
      s, [](const std::string& x, std::size_t* u) { return std::stoi(x, u); }, v);
}

bool ReadInt64(const std::string& s, long long* v) {
  return ReadWhole<long long>(
      s, [](const std::string& x, std::size_t* u) { return std::stoll(x, u); }, v);
}

bool ReadDouble(const std::string& s, double* v) {
  return ReadWhole<double>(
      s, [](const std::string& x, std::size_t* u) { return std::stod(x, u); }, v);
}

}  // namespace

std::string Excerpt(std::string_view value) {
  if (value.size() <= kMaxEchoedChars) return std::string(value);
  std::size_t cut = kMaxEchoedChars;
  // Back to the start of a UTF-8 sequence (continuation bytes are 10xxxxxx).
  while (cut > 0 && (static_cast<unsigned char>(value[cut]) & 0xC0) == 0x80) --cut;
  const auto chars = std::count_if(value.begin(), value.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  });
  return fmt::format("{}\u2026 ({} characters)", value.substr(0, cut), chars);
}

std::vector<std::string> SplitList(const std::string& text, const std::string& where) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty())
      throw InputError(
          fmt::format("{}: item {} of '{}' is empty", where, out.size() + 1, Excerpt(text)));
    out.push_back(std::move(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::string> SplitNameList(const std::string& text, const std::string& where) {
  std::vector<std::string> out = SplitList(text, where);
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (out[i] == out[j])
        throw InputError(fmt::format("{}: '{}' is listed twice", where, Excerpt(out[i])));
  return out;
}

std::vector<int> ParseIntList(const std::string& text, const std::string& where) {
  std::vector<int> out;
  for (const auto& item : SplitList(text, where)) {
    int v = 0;
    if (!ReadInt(item, &v))
      throw InputError(fmt::format("{}: '{}' is not an integer", where, Excerpt(item)));
    out.push_back(v);
  }
  if (out.empty())
    throw InputError(fmt::format("{}: expected a comma-separated list of integers", where));
  return out;
}

std::vector<double> ParseDoubleList(const std::string& text, const std::string& where) {
  std::vector<double> out;
  for (const auto& item : SplitList(text, where)) out.push_back(ParseDouble(item, where));
  if (out.empty())
    throw InputError(fmt::format("{}: expected a comma-separated list of numbers", where));
  return out;
}

int ParseInt(const std::string& text, const std::string& where) {
  int v = 0;
  if (!ReadInt(text, &v))
    throw InputError(fmt::format("{}: '{}' is not an integer", where, Excerpt(text)));
  return v;
}

long long ParseInt64(const std::string& text, const std::string& where) {
  long long v = 0;
  if (!ReadInt64(text, &v))
    throw InputError(fmt::format("{}: '{}' is not an integer", where, Excerpt(text)));
  return v;
}

double ParseDouble(const std::string& text, const std::string& where) {
  double v = 0.0;
  if (!ReadDouble(text, &v))
    throw InputError(fmt::format("{}: '{}' is not a number", where, Excerpt(text)));
  if (!std::isfinite(v))
    throw InputError(fmt::format("{}: '{}' is not a finite number", where, Excerpt(text)));
  return v;
}

}  // namespace ugv
