#pragma once
// The output policy every command follows (docs/cli.md, "Output files"):
//  - an output is never one of the command's inputs: paths are compared by
//    file-system identity (device and inode, after symbolic links), and a
//    directory that is replaced as a whole holds no input;
//  - a whole output is swapped in at once: a file through WriteFileAtomically
//    (files.h), a directory (a dataset) through StagedDirectory;
//  - an existing output is replaced only by a complete result: the partial
//    result of an interrupted run goes beside it (OutputTarget).

#include <string>
#include <vector>

namespace ugv {

/// A file or directory a command reads or writes, with the name of the setting
/// (the command line passes its flag) that gave it, for messages.
struct NamedPath {
  std::string name;
  std::string path;
};

enum class OutputKind {
  kFile,               ///< a file written whole
  kDirectoryOfFiles,   ///< a directory the command writes files into
  kReplacedDirectory,  ///< a directory replaced as a whole (a dataset)
};

struct OutputPath {
  std::string name;
  std::string path;
  OutputKind kind = OutputKind::kFile;
};

/// Throws InputError, before any work, when an output is one of the inputs
/// (the same file or directory, however spelled), or when a directory of kind
/// kReplacedDirectory is or contains an input. The message names both settings
/// and the path: "out m.yaml: is also the input mission m.yaml; ...". Paths that
/// do not exist (yet) match nothing.
void CheckOutputsAreNotInputs(const std::vector<NamedPath>& inputs,
                              const std::vector<OutputPath>& outputs);

/// Throws InputError naming `name` unless `dir` is a directory or can be made
/// one: "NAME DIR: is not a directory" for an existing file; creates it (and
/// its parents) otherwise.
void EnsureOutputDirectory(const std::string& dir, const std::string& name);

/// Where the partial result of an interrupted run goes when `path` already
/// holds an output: "m.json" -> "m.partial.json", "DIR" -> "DIR.partial"
/// (the extension, if any, stays last).
std::string PartialOutputPath(const std::string& path);

/// The target of a result that a run may leave unfinished. A complete result
/// goes to `path`; a partial one goes to `path` too when nothing was there at
/// construction (before the run), else to PartialOutputPath(path), so that an
/// existing output is kept.
class OutputTarget {
 public:
  explicit OutputTarget(std::string path);
  /// Where the complete result goes: `path`.
  const std::string& path() const { return path_; }
  /// True when `path` held a file or a non-empty directory at construction.
  bool existed() const { return existed_; }
  /// Where a partial result goes (as described above).
  std::string Partial();
  /// Once the complete result is in `path`: removes the partial result that
  /// this target put beside it, if any.
  void RemovePartial() const;

 private:
  std::string path_;
  bool existed_ = false;
  bool partial_beside_ = false;  ///< Partial() pointed beside `path`
};

/// A directory written aside and swapped in at once. The files go into a
/// temporary sibling directory (the same file system); Commit() exchanges it
/// with `dir` (renameat2 RENAME_EXCHANGE, a plain rename when `dir` is missing
/// or empty) and removes the old contents, so that a reader sees either the old
/// directory or the new one, never a mix. Destroyed uncommitted (an error, an
/// interruption), the temporary is removed and `dir` is left as it was.
class StagedDirectory {
 public:
  /// Creates the temporary beside `dir` (a symbolic link is followed to the
  /// directory it names); throws InputError naming `dir` when it cannot.
  explicit StagedDirectory(const std::string& dir);
  ~StagedDirectory();
  StagedDirectory(StagedDirectory&& other) noexcept;
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  StagedDirectory& operator=(StagedDirectory&&) = delete;

  /// Where the files are written until Commit().
  const std::string& path() const { return staging_; }
  /// The directory that Commit() replaces.
  const std::string& target() const { return target_; }
  void Commit();

 private:
  std::string target_;
  std::string staging_;
  bool committed_ = false;
};

}  // namespace ugv
