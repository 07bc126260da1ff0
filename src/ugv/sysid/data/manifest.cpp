#include "ugv/sysid/data/manifest.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "ugv/core/error.h"
#include "ugv/core/files.h"
#include "ugv/core/output_files.h"
#include "ugv/core/text.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

std::vector<Channel> ReadChannels(const YamlMap& root, const std::string& key) {
  YAML::Node list = root.Raw(key);
  if (!list.IsSequence() || list.size() == 0)
    throw InputError(
        fmt::format("{}: '{}' must be a non-empty list of {{name, unit}}", root.where(), key));
  std::vector<Channel> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap c(list[i], fmt::format("{}: {}[{}]", root.where(), key, i));
    out.push_back({c.String("name"), c.String("unit", ""), c.String("quantity", "")});
    CheckChannelQuantity(out.back().quantity, c.where());
    c.RejectUnknownKeys();
    for (std::size_t k = 0; k + 1 < out.size(); ++k)
      if (out[k].name == out.back().name)
        throw InputError(fmt::format("{} (line {}): {}[{}]: duplicate channel name '{}'",
                                     root.where(), list[i].Mark().line + 1, key, i,
                                     out.back().name));
  }
  return out;
}

// The optional `preprocessing:` block. Messages are "FILE:LINE: preprocessing.KEY: ..."
// like the CSV reader's, as a typo in a filter setting silently changes every model.
Preprocessing ReadPreprocessing(const YAML::Node& node, const std::string& path, double ts) {
  auto at = [&path](const YAML::Node& n) { return fmt::format("{}:{}", path, n.Mark().line + 1); };
  if (!node.IsMap())
    throw InputError(fmt::format(
        "{}: 'preprocessing' must be a mapping with keys detrend, lowpass_hz, clip_outliers",
        at(node)));
  Preprocessing p;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    const std::string where = fmt::format("{}: preprocessing.{}", at(v), key);
    if (key != "detrend" && key != "lowpass_hz" && key != "clip_outliers")
      throw InputError(
          fmt::format("{}: preprocessing: unknown key '{}' (keys: detrend, lowpass_hz, "
                      "clip_outliers)",
                      at(kv.first), key));
    if (!v.IsScalar())
      throw InputError(
          fmt::format("{}: expected a {}", where, key == "detrend" ? "word" : "number"));
    if (key == "detrend") {
      p.detrend = ParseDetrend(v.Scalar(), where);
      continue;
    }
    double x = 0.0;
    if (!YAML::convert<double>::decode(v, x))
      throw InputError(fmt::format("{}: expected a number, got '{}'", where, Excerpt(v.Scalar())));
    if (key == "lowpass_hz") {
      CheckLowpassHz(x, ts, where);
      p.lowpass_hz = x;
    } else {
      CheckClipOutliers(x, where);
      p.clip_outliers = x;
    }
  }
  return p;
}

}  // namespace

Manifest LoadManifest(const std::string& path) {
  YamlMap root(LoadYamlFile(path), path);
  if (root.String("format") != "ugv-dataset")
    throw InputError(fmt::format("{}: 'format' must be 'ugv-dataset'", path));
  if (const int v = root.Integer("version"); v != 1)
    throw InputError(
        fmt::format("{}: unsupported manifest version {} (this build reads version 1)", path, v));
  Manifest m;
  m.sample_time_s = root.Number("sample_time_s");
  if (!(m.sample_time_s > 0.0))
    throw InputError(fmt::format("{}: 'sample_time_s' must be > 0", path));
  m.time_column = root.String("time_column", "");
  m.inputs = ReadChannels(root, "inputs");
  m.outputs = ReadChannels(root, "outputs");
  if (root.Has("seed")) {
    m.has_seed = true;
    const YAML::Node seed = root.Raw("seed");
    const std::string text = seed.IsScalar() ? seed.Scalar() : std::string();
    std::size_t used = 0;
    try {
      m.seed = std::stoull(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size() || text[0] == '-')
      throw InputError(fmt::format("{} (line {}): 'seed': expected a whole number >= 0, got '{}'",
                                   path, seed.Mark().line + 1, text));
  }
  YAML::Node list = root.Raw("experiments");
  if (!list.IsSequence() || list.size() == 0)
    throw InputError(fmt::format("{}: 'experiments' must be a non-empty list", path));
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap e(list[i], fmt::format("{}: experiments[{}]", path, i));
    ManifestEntry entry;
    entry.name = e.String("name");
    entry.file = e.String("file");
    const std::string role = e.String("role");
    if (role == "estimation") {
      entry.role = ExperimentRole::kEstimation;
    } else if (role == "validation") {
      entry.role = ExperimentRole::kValidation;
    } else {
      throw InputError(
          fmt::format("{}: experiments[{}].role must be 'estimation' or 'validation', got '{}'",
                      path, i, role));
    }
    entry.kind = e.String("kind", "");
    e.RejectUnknownKeys();
    for (std::size_t k = 0; k < m.experiments.size(); ++k)
      if (m.experiments[k].name == entry.name)
        throw InputError(
            fmt::format("{}:{}: experiments[{}]: duplicate experiment name '{}' (also "
                        "experiments[{}])",
                        path, list[i].Mark().line + 1, i, entry.name, k));
    if (!std::filesystem::exists(dir / entry.file))
      throw InputError(fmt::format("{}: experiments[{}]: file '{}' not found", path, i,
                                   (dir / entry.file).string()));
    // /dev/zero or a FIFO would have no size to limit, or block the reader.
    RequireRegularFile(
        (dir / entry.file).string(),
        fmt::format("{}:{}: experiments[{}]: file", path, list[i]["file"].Mark().line + 1, i));
    m.experiments.push_back(entry);
  }
  if (root.Has("preprocessing"))
    m.preprocessing = ReadPreprocessing(root.Raw("preprocessing"), path, m.sample_time_s);
  // Provenance blocks are free-form and not interpreted here.
  if (root.Has("twin")) root.Raw("twin");
  if (root.Has("protocol")) root.Raw("protocol");
  if (root.Has("import")) root.Raw("import");
  if (root.Has("description")) root.Raw("description");
  root.RejectUnknownKeys();
  return m;
}

namespace {

// What a dataset directory holds: its manifest, CSV files, and the temporaries
// of an interrupted write (".NAME.tmp-...").
bool PartOfDataset(const std::filesystem::directory_entry& e) {
  const std::string name = e.path().filename().string();
  if (name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos) return true;
  std::error_code ec;
  return e.is_regular_file(ec) && (name == "dataset.yaml" || e.path().extension() == ".csv");
}

}  // namespace

void CheckDatasetDir(const std::string& dir, bool overwrite, const std::string& hint) {
  namespace fs = std::filesystem;
  if (dir.empty()) throw InputError("the dataset directory name is empty");
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw InputError(fmt::format("{}: is not a directory", dir));
  const fs::path manifest_path = fs::path(dir) / "dataset.yaml";
  const bool has_dataset = fs::exists(manifest_path, ec);
  if (has_dataset && !overwrite)
    throw InputError(
        fmt::format("{}: a dataset already exists there ({})", manifest_path.string(), hint));
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (has_dataset && PartOfDataset(e)) continue;
    throw InputError(
        has_dataset
            ? fmt::format("{}: holds {}, which is not part of the dataset there; the directory "
                          "is replaced as a whole, so move it away or choose another directory",
                          dir, e.path().filename().string())
            : fmt::format("{}: is not empty and holds no dataset.yaml (it has {}); a dataset is "
                          "written into a new or empty directory",
                          dir, e.path().filename().string()));
  }
}

void WriteDatasetDir(const std::string& dir, bool overwrite, const std::string& hint,
                     const std::function<Manifest(const std::string& files_dir)>& write_files) {
  CheckDatasetDir(dir, overwrite, hint);
  StagedDirectory staged(dir);
  const Manifest m = write_files(staged.path());
  WriteManifest((std::filesystem::path(staged.path()) / "dataset.yaml").string(), m);
  staged.Commit();
}

void WriteManifest(const std::string& path, const Manifest& m) {
  std::string s;
  s += "# Dataset manifest (format documented in docs/data.md).\n";
  s += "format: ugv-dataset\nversion: 1\n";
  s += fmt::format("sample_time_s: {}\n", FormatDouble(m.sample_time_s));
  if (!m.time_column.empty()) s += fmt::format("time_column: {}\n", m.time_column);
  if (m.has_seed) s += fmt::format("seed: {}\n", m.seed);
  for (const auto* group : {&m.inputs, &m.outputs}) {
    s += group == &m.inputs ? "inputs:\n" : "outputs:\n";
    for (const auto& c : *group)
      s += c.quantity.empty() ? fmt::format("  - {{name: {}, unit: \"{}\"}}\n", c.name, c.unit)
                              : fmt::format("  - {{name: {}, unit: \"{}\", quantity: {}}}\n",
                                            c.name, c.unit, c.quantity);
  }
  s += "experiments:\n";
  for (const auto& e : m.experiments)  // an experiment without a kind has no 'kind' key
    s += fmt::format("  - {{name: {}, file: {}, role: {}{}}}\n", e.name, e.file,
                     e.role == ExperimentRole::kEstimation ? "estimation" : "validation",
                     e.kind.empty() ? "" : ", kind: " + e.kind);
  if (m.preprocessing.active())
    s += fmt::format("preprocessing:\n  detrend: {}\n  lowpass_hz: {}\n  clip_outliers: {}\n",
                     ToString(m.preprocessing.detrend), FormatDouble(m.preprocessing.lowpass_hz),
                     FormatDouble(m.preprocessing.clip_outliers));
  s += m.extra_yaml;
  WriteFileAtomically(path, s);
}

namespace {

RoleSplit LoadData(const std::string& path, const Manifest& m, const Preprocessing& p,
                   const std::string& where) {
  RoleSplit split{Dataset(m.sample_time_s, m.inputs, m.outputs),
                  Dataset(m.sample_time_s, m.inputs, m.outputs), p};
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<std::string> in_names, out_names;
  for (const auto& c : m.inputs) in_names.push_back(c.name);
  for (const auto& c : m.outputs) out_names.push_back(c.name);
  for (const auto& entry : m.experiments) {
    Experiment e = ExperimentFromCsv((dir / entry.file).string(), in_names, out_names,
                                     m.sample_time_s, m.time_column);
    e.name = entry.name;
    e.kind = entry.kind;
    (entry.role == ExperimentRole::kEstimation ? split.estimation : split.validation)
        .Add(std::move(e));
  }
  if (split.estimation.empty())
    throw InputError(fmt::format("{}: no experiment has role 'estimation'", path));
  // Both parts alike: a model fitted on detrended data expects detrended inputs.
  split.estimation = Preprocess(split.estimation, p, where);
  split.validation = Preprocess(split.validation, p, where);
  return split;
}

}  // namespace

RoleSplit LoadManifestData(const std::string& path) {
  const Manifest m = LoadManifest(path);
  return LoadData(path, m, m.preprocessing, path + ": preprocessing");
}

RoleSplit LoadManifestData(const std::string& path, const Preprocessing& p,
                           const std::string& where) {
  return LoadData(path, LoadManifest(path), p, where);
}

}  // namespace ugv
