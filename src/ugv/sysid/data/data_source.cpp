#include "ugv/sysid/data/data_source.h"

#include <fmt/format.h>

#include <filesystem>

#include "ugv/core/error.h"
#include "ugv/core/files.h"

namespace ugv {
namespace {

std::string Extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

Experiment LoadFile(const std::string& path, const std::vector<std::string>& in,
                    const std::vector<std::string>& out, double ts, const std::string& setting) {
  if (!std::filesystem::exists(path))
    throw InputError(fmt::format("{}: file '{}' not found", setting, path));
  RequireRegularFile(path, setting);
  const std::string ext = Extension(path);
  if (ext == ".csv") return ExperimentFromCsv(path, in, out, ts);
  if (ext == ".mat") return ExperimentFromMat(path, in, out);
  throw InputError(
      fmt::format("{}: '{}' is not a dataset manifest (.yaml), .csv or .mat file", setting, path));
}

// The given preprocessing values checked against the data's sample time, by name.
void CheckGiven(const Preprocessing& p, const DataSource::Given& given, bool all, double ts,
                const DataSource::Names& names) {
  if (all || given.lowpass_hz) CheckLowpassHz(p.lowpass_hz, ts, names.lowpass_hz);
  if (all || given.clip_outliers) CheckClipOutliers(p.clip_outliers, names.clip_outliers);
}

}  // namespace

namespace {

RoleSplit LoadUnchecked(const DataSource& s) {
  const DataSource::Names& n = s.names;
  const std::string ext = Extension(s.path);
  if (ext == ".yaml" || ext == ".yml") {
    RequireRegularFile(s.path, n.path);
    if (!s.inputs.empty() || !s.outputs.empty() || s.sample_time_s > 0.0 || !s.val_path.empty())
      throw InputError(fmt::format(
          "{}/{}/{}/{} do not apply to a dataset manifest (it names its channels, sample time "
          "and validation experiments)",
          n.inputs, n.outputs, n.sample_time_s, n.val_path));
    const Manifest m = LoadManifest(s.path);
    Preprocessing p = m.preprocessing;
    if (s.preprocess_given.detrend) p.detrend = s.preprocess.detrend;
    if (s.preprocess_given.lowpass_hz) p.lowpass_hz = s.preprocess.lowpass_hz;
    if (s.preprocess_given.clip_outliers) p.clip_outliers = s.preprocess.clip_outliers;
    CheckGiven(s.preprocess, s.preprocess_given, false, m.sample_time_s, n);
    const bool flags = s.preprocess_given.detrend || s.preprocess_given.lowpass_hz ||
                       s.preprocess_given.clip_outliers;
    return LoadManifestData(s.path, p,
                            s.path + ": preprocessing" + (flags ? " with the given settings" : ""));
  }
  if (s.inputs.empty()) throw InputError(n.inputs + ": name the input column(s) of " + s.path);
  if (s.outputs.empty()) throw InputError(n.outputs + ": name the output column(s) of " + s.path);
  if (!(s.sample_time_s > 0.0))
    throw InputError(n.sample_time_s + ": give the sample time in seconds (> 0) for " + s.path);
  std::vector<Channel> in, out;
  for (const auto& c : s.inputs) in.push_back({c, ""});
  for (const auto& c : s.outputs) out.push_back({c, ""});
  CheckGiven(s.preprocess, s.preprocess_given, true, s.sample_time_s, n);
  RoleSplit split{Dataset(s.sample_time_s, in, out), Dataset(s.sample_time_s, in, out),
                  s.preprocess};
  Experiment e = LoadFile(s.path, s.inputs, s.outputs, s.sample_time_s, n.path);
  e.name = "estimation";
  split.estimation.Add(std::move(e));
  if (!s.val_path.empty()) {
    const auto& vi = s.val_inputs.empty() ? s.inputs : s.val_inputs;
    const auto& vo = s.val_outputs.empty() ? s.outputs : s.val_outputs;
    if (vi.size() != s.inputs.size() || vo.size() != s.outputs.size())
      throw InputError(fmt::format("{}/{}: give {} input and {} output columns like {} and {}",
                                   n.val_inputs, n.val_outputs, s.inputs.size(), s.outputs.size(),
                                   n.inputs, n.outputs));
    Experiment v = LoadFile(s.val_path, vi, vo, s.sample_time_s, n.val_path);
    v.name = "validation";
    split.validation.Add(std::move(v));
  } else if (!s.val_inputs.empty() || !s.val_outputs.empty()) {
    throw InputError(fmt::format("{}/{} need {} FILE", n.val_inputs, n.val_outputs, n.val_path));
  }
  const std::string preprocessing = n.detrend + "/" + n.lowpass_hz + "/" + n.clip_outliers;
  split.estimation = Preprocess(split.estimation, s.preprocess, preprocessing);
  split.validation = Preprocess(split.validation, s.preprocess, preprocessing);
  return split;
}

}  // namespace

RoleSplit LoadDataSource(const DataSource& s) {
  RoleSplit split = LoadUnchecked(s);
  RejectGrossOutliers(split.estimation, s.path, s.names.clip_outliers);
  RejectGrossOutliers(split.validation, s.val_path.empty() ? s.path : s.val_path,
                      s.names.clip_outliers);
  return split;
}

}  // namespace ugv
