#include "ugv/sysid/data_source.h"

#include <fmt/format.h>

#include <filesystem>

#include "ugv/core/error.h"

namespace ugv {
namespace {

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

Experiment LoadFile(const std::string& path, const std::vector<std::string>& in,
                    const std::vector<std::string>& out, double ts, const std::string& flag) {
  if (!std::filesystem::exists(path))
    throw InputError(fmt::format("{}: file '{}' not found", flag, path));
  const std::string ext = Extension(path);
  if (ext == ".csv") return ExperimentFromCsv(path, in, out, ts);
  if (ext == ".mat") return ExperimentFromMat(path, in, out);
  throw InputError(
      fmt::format("{}: '{}' is not a dataset manifest (.yaml), .csv or .mat file", flag, path));
}

// The flags' values checked against the data's sample time, named by flag.
void CheckFlags(const Preprocessing& p, const DataSource::Given& given, bool all, double ts) {
  if (all || given.lowpass_hz) CheckLowpassHz(p.lowpass_hz, ts, "--lowpass");
  if (all || given.clip_outliers) CheckClipOutliers(p.clip_outliers, "--clip-outliers");
}

}  // namespace

namespace {

RoleSplit LoadUnchecked(const DataSource& s) {
  const std::string ext = Extension(s.path);
  if (ext == ".yaml" || ext == ".yml") {
    if (!s.inputs.empty() || !s.outputs.empty() || s.sample_time_s > 0.0 || !s.val_path.empty())
      throw InputError(
          "--inputs/--outputs/--ts/--val-data do not apply to a dataset manifest (it names its "
          "channels, "
          "sample time and validation experiments)");
    const Manifest m = LoadManifest(s.path);
    Preprocessing p = m.preprocessing;
    if (s.preprocess_given.detrend) p.detrend = s.preprocess.detrend;
    if (s.preprocess_given.lowpass_hz) p.lowpass_hz = s.preprocess.lowpass_hz;
    if (s.preprocess_given.clip_outliers) p.clip_outliers = s.preprocess.clip_outliers;
    CheckFlags(s.preprocess, s.preprocess_given, false, m.sample_time_s);
    const bool flags = s.preprocess_given.detrend || s.preprocess_given.lowpass_hz ||
                       s.preprocess_given.clip_outliers;
    return LoadManifestData(
        s.path, p, s.path + ": preprocessing" + (flags ? " with the command-line flags" : ""));
  }
  if (s.inputs.empty()) throw InputError("--inputs: name the input column(s) of " + s.path);
  if (s.outputs.empty()) throw InputError("--outputs: name the output column(s) of " + s.path);
  if (!(s.sample_time_s > 0.0))
    throw InputError("--ts: give the sample time in seconds (> 0) for " + s.path);
  std::vector<Channel> in, out;
  for (const auto& c : s.inputs) in.push_back({c, ""});
  for (const auto& c : s.outputs) out.push_back({c, ""});
  CheckFlags(s.preprocess, s.preprocess_given, true, s.sample_time_s);
  RoleSplit split{Dataset(s.sample_time_s, in, out), Dataset(s.sample_time_s, in, out),
                  s.preprocess};
  Experiment e = LoadFile(s.path, s.inputs, s.outputs, s.sample_time_s, "--data");
  e.name = "estimation";
  split.estimation.Add(std::move(e));
  if (!s.val_path.empty()) {
    const auto& vi = s.val_inputs.empty() ? s.inputs : s.val_inputs;
    const auto& vo = s.val_outputs.empty() ? s.outputs : s.val_outputs;
    if (vi.size() != s.inputs.size() || vo.size() != s.outputs.size())
      throw InputError(fmt::format(
          "--val-inputs/--val-outputs: give {} input and {} output columns like --inputs and "
          "--outputs",
          s.inputs.size(), s.outputs.size()));
    Experiment v = LoadFile(s.val_path, vi, vo, s.sample_time_s, "--val-data");
    v.name = "validation";
    split.validation.Add(std::move(v));
  } else if (!s.val_inputs.empty() || !s.val_outputs.empty()) {
    throw InputError("--val-inputs/--val-outputs need --val-data FILE");
  }
  split.estimation =
      Preprocess(split.estimation, s.preprocess, "--detrend/--lowpass/--clip-outliers");
  split.validation =
      Preprocess(split.validation, s.preprocess, "--detrend/--lowpass/--clip-outliers");
  return split;
}

}  // namespace

RoleSplit LoadDataSource(const DataSource& s) {
  RoleSplit split = LoadUnchecked(s);
  RejectGrossOutliers(split.estimation, s.path);
  RejectGrossOutliers(split.validation, s.val_path.empty() ? s.path : s.val_path);
  return split;
}

}  // namespace ugv
