#pragma once
// The output policy of the commands (ugv/core/output_files.h, docs/cli.md
// "Output files"), from their flags: every command lists what it reads and
// what it writes, and one check refuses, before any work, an output that is
// one of the inputs.

#include <string>
#include <vector>

#include "sim_options.h"
#include "ugv/core/output_files.h"

namespace ugv::cli {

/// A command's input and output paths by flag.
class CommandPaths {
 public:
  /// A file or directory the command reads (empty: not given, ignored).
  CommandPaths& Input(const std::string& flag, const std::string& path);
  /// Each element of a comma-separated list that names a file (missions,
  /// plants); names of built-in choices match no file and are harmless.
  CommandPaths& Inputs(const std::string& flag, const std::string& list);
  /// A data source: a dataset manifest with the experiment files it lists
  /// (a manifest that cannot be read is left to the loader's message), or
  /// a CSV / .mat file.
  CommandPaths& Dataset(const std::string& flag, const std::string& path);
  /// The files of the mission flags (sim_options.h): --mission, --plant, --settings.
  CommandPaths& Missions(const MissionFlags& flags);
  CommandPaths& Output(const std::string& flag, const std::string& path,
                       OutputKind kind = OutputKind::kFile);
  /// CheckOutputsAreNotInputs over what was listed.
  void Check() const;
  /// Check(), then EnsureOutputDirectory for every output of kind
  /// kDirectoryOfFiles ("--out FILE: is not a directory"), before any work.
  void CheckAndMakeDirectories() const;

 private:
  std::vector<NamedPath> inputs_;
  std::vector<OutputPath> outputs_;
};

}  // namespace ugv::cli
