#include "ugv/core/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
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

namespace {

// Creates a file beside `target` that no one else uses (".NAME.tmp-PID-N"), with
// the permissions a new file gets (or those of the file it replaces); its name
// goes to `tmp`. -1 on failure.
int CreateSibling(const std::filesystem::path& target, std::string& tmp) {
  static std::atomic<unsigned> counter{0};
  std::error_code ec;
  const auto old = std::filesystem::status(target, ec);
  for (int attempt = 0; attempt < 100; ++attempt) {
    tmp = (target.parent_path() /
           fmt::format(".{}.tmp-{}-{}", target.filename().string(), getpid(), counter.fetch_add(1)))
              .string();
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      if (!ec && std::filesystem::is_regular_file(old))
        ::fchmod(fd, static_cast<mode_t>(old.permissions()));
      return fd;
    }
    if (errno != EEXIST) return -1;
  }
  return -1;
}

bool WriteFd(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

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
  // A symbolic link keeps pointing at the file it names, which gets the new text.
  std::filesystem::path target(path);
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec)))
    target = std::filesystem::weakly_canonical(path, ec);
  std::string tmp;
  const int fd = CreateSibling(target, tmp);
  if (fd < 0) throw InputError(fmt::format("{}: cannot write file ({})", path, strerror(errno)));
  const bool written = WriteFd(fd, text);
  if (::close(fd) != 0 || !written) {
    std::filesystem::remove(tmp, ec);
    throw InputError(fmt::format("{}: cannot write file", path));
  }
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(fmt::format("{}: cannot write file ({})", path, ec.message()));
  }
}

}  // namespace ugv
