#include "ugv/core/output_files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>

#include "ugv/core/error.h"

namespace ugv {
namespace fs = std::filesystem;

namespace {

bool SameEntry(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  const bool same = fs::equivalent(a, b, ec);
  return !ec && same;
}

// True when `dir` is `p` or one of the directories above it (after links).
bool Contains(const fs::path& dir, const fs::path& p) {
  std::error_code ec;
  fs::path at = fs::canonical(p, ec);
  if (ec || !fs::is_directory(dir, ec)) return false;
  while (true) {
    if (SameEntry(dir, at)) return true;
    if (at == at.parent_path() || at.empty()) return false;
    at = at.parent_path();
  }
}

bool NonEmpty(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(p, ec))) return false;
  if (!fs::is_directory(p, ec)) return true;
  return fs::directory_iterator(p, ec) != fs::directory_iterator();
}

// A name beside `target` that is not taken: ".NAME.tmp-PID-N".
std::string SiblingName(const fs::path& target, int n) {
  static std::atomic<unsigned> counter{0};
  return (target.parent_path() / fmt::format(".{}.tmp-{}-{}-{}", target.filename().string(),
                                             getpid(), counter.fetch_add(1), n))
      .string();
}

// Removes what writers of `target` that no longer run left beside it (killed
// before they could clean up): ".NAME.tmp-PID-..." with PID not alive.
void RemoveStaleTemporaries(const fs::path& target) {
  const std::string prefix = fmt::format(".{}.tmp-", target.filename().string());
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(target.parent_path(), ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    const bool dead =
        pid > 0 && pid != getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
    if (dead) fs::remove_all(e.path(), ec);
  }
}

}  // namespace

void CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs,
                              const std::vector<OutputPath>& outputs) {
  for (const OutputPath& out : outputs) {
    if (out.path.empty()) continue;
    for (const NamedPath& in : inputs) {
      if (in.path.empty()) continue;
      if (SameEntry(out.path, in.path))
        throw InputError(fmt::format(
            "{} {}: the same file as {} {}; an output never replaces an input, choose another {}",
            out.name, out.path, in.name, in.path, out.name));
      if (out.kind == OutputKind::kReplacedDirectory && Contains(out.path, in.path))
        throw InputError(fmt::format(
            "{} {}: holds {} {}; the directory is replaced as a whole, so no input may be in it, "
            "choose another {}",
            out.name, out.path, in.name, in.path, out.name));
    }
  }
}

void EnsureOutputDirectory(const std::string& dir, const std::string& name) {
  if (dir.empty()) throw InputError(fmt::format("{}: the directory name is empty", name));
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw InputError(fmt::format("{} {}: is not a directory", name, dir));
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError(fmt::format("{} {}: cannot create the directory ({})", name, dir,
                                 ec ? ec.message() : "a file is in the way"));
}

std::string PartialOutputPath(const std::string& path) {
  fs::path p(path);
  while (!p.empty() && !p.has_filename()) p = p.parent_path();  // "DIR/" names DIR
  const std::string ext = p.extension().string();
  return (p.parent_path() / (p.stem().string() + ".partial" + ext)).string();
}

OutputTarget::OutputTarget(std::string path) : path_(std::move(path)), existed_(NonEmpty(path_)) {}

std::string OutputTarget::Partial() {
  if (!existed_) return path_;
  partial_beside_ = true;
  return PartialOutputPath(path_);
}

void OutputTarget::RemovePartial() const {
  if (!partial_beside_) return;
  std::error_code ec;
  fs::remove_all(PartialOutputPath(path_), ec);
}

StagedDirectory::StagedDirectory(const std::string& dir) {
  if (dir.empty()) throw InputError("the output directory name is empty");
  std::error_code ec;
  target_ = fs::weakly_canonical(fs::absolute(dir), ec).string();
  if (ec) target_ = fs::absolute(dir).string();
  while (!target_.empty() && target_.back() == '/' && target_.size() > 1) target_.pop_back();
  if (fs::exists(target_, ec) && !fs::is_directory(target_, ec))
    throw InputError(fmt::format("{}: is not a directory", dir));
  fs::create_directories(fs::path(target_).parent_path(), ec);
  RemoveStaleTemporaries(target_);
  for (int n = 0; staging_.empty(); ++n) {
    const std::string name = SiblingName(target_, n);
    if (::mkdir(name.c_str(), 0777) == 0) {
      staging_ = name;
    } else if (errno != EEXIST || n > 100) {
      throw InputError(
          fmt::format("{}: cannot create a directory beside it ({})", dir, std::strerror(errno)));
    }
  }
  // The new directory keeps the old one's permissions.
  if (const auto st = fs::status(target_, ec); !ec && fs::is_directory(st))
    fs::permissions(staging_, st.permissions(), ec);
}

StagedDirectory::StagedDirectory(StagedDirectory&& other) noexcept
    : target_(std::move(other.target_)),
      staging_(std::move(other.staging_)),
      committed_(other.committed_) {
  other.committed_ = true;  // the moved-from object owns nothing
}

StagedDirectory::~StagedDirectory() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedDirectory::Commit() {
  UGV_DEMAND(!committed_);
  // A missing or empty target is replaced by a plain rename.
  if (::rename(staging_.c_str(), target_.c_str()) == 0) {
    committed_ = true;
    return;
  }
  if (errno != ENOTEMPTY && errno != EEXIST)
    throw InputError(fmt::format("{}: cannot put the new directory in place ({})", target_,
                                 std::strerror(errno)));
  std::error_code cwd_ec;
  const bool in_target = SameEntry(fs::current_path(cwd_ec), target_);
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) != 0) {
    // File systems without the exchange: move the old one aside first.
    const std::string old = SiblingName(target_, 0) + ".old";
    if (::rename(target_.c_str(), old.c_str()) != 0)
      throw InputError(fmt::format("{}: cannot put the new directory in place ({})", target_,
                                   std::strerror(errno)));
    if (::rename(staging_.c_str(), target_.c_str()) != 0) {
      const int error = errno;
      ::rename(old.c_str(), target_.c_str());  // the old directory back
      throw InputError(fmt::format("{}: cannot put the new directory in place ({})", target_,
                                   std::strerror(error)));
    }
    staging_ = old;
  }
  committed_ = true;
  std::error_code ec;
  if (in_target) fs::current_path(target_, ec);  // work on in the new directory, not the old
  fs::remove_all(staging_, ec);                  // now the old contents
}

}  // namespace ugv
