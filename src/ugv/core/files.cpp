#include "ugv/core/files.h"

#include <fmt/format.h>

#include <cctype>
#include <cstdio>
#include <filesystem>

#include "ugv/core/error.h"

namespace ugv {

std::string SafeFileStem(const std::string& name) {
  std::string s;
  for (const char c : name) {
    const bool keep =
        std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
    const char out = keep ? c : '_';
    if (s.empty() && (out == '.' || out == '_')) continue;  // no hidden file, no leading "_.._"
    if (out == '.' && s.back() == '.') {
      s.back() = '_';  // no ".." anywhere
      continue;
    }
    s += out;
  }
  return s.empty() ? std::string("unnamed") : s;
}

namespace {

// Writes all of `text` to `path` (created or truncated); false on any failure.
bool WriteAll(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

void CheckInputFile(const std::string& path, unsigned long long max_bytes, const char* kind) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(fmt::format("{}: is a directory, not {}", path, kind));
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes)
    throw InputError(fmt::format("{}: {:.1f} MiB is more than the {} MiB {} may have", path,
                                 static_cast<double>(size) / (1 << 20), max_bytes >> 20, kind));
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  if (path.empty()) throw InputError("the output file name is empty");
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    if (std::filesystem::is_directory(status))
      throw InputError(fmt::format("{}: is a directory, not a file", path));
    if (!WriteAll(path, text)) throw InputError(fmt::format("{}: write failed", path));
    return;
  }
  const std::string tmp = path + ".tmp";
  if (!WriteAll(tmp, text)) {
    std::filesystem::remove(tmp, ec);
    throw InputError(fmt::format("{}: cannot write file", path));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(fmt::format("{}: cannot write file ({})", path, ec.message()));
  }
}

}  // namespace ugv
