#include "output_paths.h"

#include <filesystem>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv::cli {

CommandPaths& CommandPaths::Input(const std::string& flag, const std::string& path) {
  if (!path.empty()) inputs_.push_back({flag, path});
  return *this;
}

CommandPaths& CommandPaths::Inputs(const std::string& flag, const std::string& list) {
  if (std::filesystem::exists(list)) return Input(flag, list);  // a name holding a comma
  for (const std::string& item : SplitList(list, flag)) Input(flag, item);
  return *this;
}

CommandPaths& CommandPaths::Dataset(const std::string& flag, const std::string& path) {
  Input(flag, path);
  const std::string ext = std::filesystem::path(path).extension().string();
  if ((ext != ".yaml" && ext != ".yml") || !std::filesystem::is_regular_file(path)) return *this;
  try {
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    for (const ManifestEntry& e : LoadManifest(path).experiments)
      Input(flag, (dir / e.file).string());
  } catch (const InputError&) {
    // The loader reports a broken manifest in its own words, after this check.
  }
  return *this;
}

CommandPaths& CommandPaths::Missions(const MissionFlags& flags) {
  return Inputs("--mission", flags.mission)
      .Inputs("--plant", flags.plant)
      .Input("--settings", flags.settings);
}

CommandPaths& CommandPaths::Output(const std::string& flag, const std::string& path,
                                   OutputKind kind) {
  if (!path.empty()) outputs_.push_back({flag, path, kind});
  return *this;
}

void CommandPaths::Check() const { CheckOutputsAreNotInputs(inputs_, outputs_); }

void CommandPaths::CheckAndMakeDirectories() const {
  Check();
  for (const OutputPath& out : outputs_)
    if (out.kind == OutputKind::kDirectoryOfFiles) EnsureOutputDirectory(out.path, out.name);
}

}  // namespace ugv::cli
