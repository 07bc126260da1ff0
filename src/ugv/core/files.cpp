#include "ugv/core/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

namespace {

// The type of a file that is not a regular file, as messages name it.
std::string TypeName(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string NotRegularMessage(const std::string& path, const std::string& type, const char* kind) {
  return fmt::format("{}: is {}, not a regular file ({} must be one)", path, type, kind);
}

std::string TooLargeMessage(const std::string& path, unsigned long long size,
                            unsigned long long max_bytes, const char* kind) {
  if (max_bytes < (1ull << 20))
    return fmt::format("{}: more than the {} bytes {} may have", path, max_bytes, kind);
  return fmt::format("{}: {:.1f} MiB is more than the {} MiB {} may have", path,
                     static_cast<double>(size) / (1 << 20), max_bytes >> 20, kind);
}

// Closes a descriptor on every path out.
struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string NonRegularFileType(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return "";
  return TypeName(st.st_mode);
}

void CheckInputFile(const std::string& path, unsigned long long max_bytes, const char* kind) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return;
  if (!S_ISREG(st.st_mode)) throw InputError(NotRegularMessage(path, TypeName(st.st_mode), kind));
  const auto size = static_cast<unsigned long long>(st.st_size);
  if (size > max_bytes) throw InputError(TooLargeMessage(path, size, max_bytes, kind));
}

void RequireRegularFile(const std::string& path, const std::string& where) {
  const std::string type = NonRegularFileType(path);
  if (!type.empty())
    throw InputError(fmt::format("{}: '{}' is {}, not a regular file", where, path, type));
}

std::optional<std::string> ReadInputFile(const std::string& path, unsigned long long max_bytes,
                                         const char* kind) {
  CheckInputFile(path, max_bytes, kind);
  const Descriptor d{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (d.fd < 0) return std::nullopt;
  struct stat st {};
  if (::fstat(d.fd, &st) != 0) return std::nullopt;
  if (!S_ISREG(st.st_mode)) throw InputError(NotRegularMessage(path, TypeName(st.st_mode), kind));
  std::string text;
  text.reserve(static_cast<std::size_t>(
      std::min<unsigned long long>(static_cast<unsigned long long>(st.st_size), max_bytes) + 1));
  char buf[1 << 16];
  while (true) {
    const unsigned long long room = max_bytes + 1 - text.size();
    const ssize_t n =
        ::read(d.fd, buf, static_cast<std::size_t>(std::min<unsigned long long>(sizeof buf, room)));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(fmt::format("{}: read failed ({})", path, std::strerror(errno)));
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > max_bytes)
      throw InputError(TooLargeMessage(path, text.size(), max_bytes, kind));
  }
  return text;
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
