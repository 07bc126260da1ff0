#pragma once
// The dataset manifest `dataset.yaml`: sample time, channels with units, the
// experiments (one CSV each, columns time_s + inputs + outputs) and their
// roles, plus free provenance (seed, generator parameters).
//
//   format: ugv-dataset
//   version: 1
//   sample_time_s: 0.1
//   time_column: time_s
//   inputs:  [{name: pwm_left_us, unit: us}, ...]
//   outputs: [{name: omega_left_rad_s, unit: rad/s}, ...]
//   experiments:
//     - {name: const_01, file: const_01.csv, role: estimation, kind: constant-pwm}
//   seed: 42            # optional provenance
//   twin: {...}         # optional provenance
//   preprocessing:      # optional, applied to every experiment (preprocess.h)
//     detrend: constant         # none | constant | linear
//     lowpass_hz: 0.5           # zero-phase Butterworth cutoff, < 0.5 / sample_time_s; 0: off
//     clip_outliers: 4          # k of median +- k * 1.4826 MAD; 0: off

#include <functional>
#include <string>
#include <vector>

#include "ugv/sysid/data/dataset.h"
#include "ugv/sysid/data/preprocess.h"

namespace ugv {

enum class ExperimentRole { kEstimation, kValidation };

struct ManifestEntry {
  std::string name;
  std::string file;  ///< relative to the manifest's directory
  ExperimentRole role = ExperimentRole::kEstimation;
  std::string kind;
};

struct Manifest {
  double sample_time_s = 0.1;
  std::string time_column = "time_s";
  std::vector<Channel> inputs;
  std::vector<Channel> outputs;
  std::vector<ManifestEntry> experiments;
  bool has_seed = false;
  unsigned long long seed = 0;
  /// The `preprocessing:` block (all off without one); values are checked on
  /// load, the cutoff against the Nyquist frequency of `sample_time_s`.
  Preprocessing preprocessing;
  std::string extra_yaml;  ///< appended verbatim when writing (e.g. the twin parameters)
};

/// Reads and checks a manifest (keys, roles, files present, preprocessing
/// values; errors name the file and, in the preprocessing block, the line).
Manifest LoadManifest(const std::string& path);
/// Writes a manifest deterministically (byte-identical for identical content).
void WriteManifest(const std::string& path, const Manifest& m);
/// Checks, before a dataset is made, that `dir` can take it: missing, empty,
/// or holding a dataset (dataset.yaml and CSV files) that `overwrite` allows
/// replacing. Throws InputError naming `dir` otherwise: a file, a dataset
/// without `overwrite` (the message ends with `hint`, how the caller allows
/// overwriting), anything that is not part of a dataset (a directory is
/// replaced as a whole, so it would be lost).
void CheckDatasetDir(const std::string& dir, bool overwrite, const std::string& hint);

/// Writes the dataset directory `dir` whole (core/output_files.h): after
/// CheckDatasetDir, `write_files` writes the experiment files into a temporary
/// directory beside `dir` and returns their manifest, which is written beside
/// them; then the new directory is swapped in for `dir` at once and the old one
/// removed. On any failure `dir` is left as it was and the temporary removed.
void WriteDatasetDir(const std::string& dir, bool overwrite, const std::string& hint,
                     const std::function<Manifest(const std::string& files_dir)>& write_files);

struct RoleSplit {
  Dataset estimation;
  Dataset validation;
  Preprocessing preprocessing{};  ///< what was applied to both (for provenance)
};
/// Loads every experiment of a manifest, split by role, and applies the
/// manifest's preprocessing to both parts.
RoleSplit LoadManifestData(const std::string& path);
/// The same with `p` applied instead of the manifest's preprocessing; `where`
/// names `p` in error messages.
RoleSplit LoadManifestData(const std::string& path, const Preprocessing& p,
                           const std::string& where);

}  // namespace ugv
