#pragma once
// Where identification data comes from on the command line: a dataset
// manifest (experiments by role), or one CSV / .mat file with named input and
// output columns, plus optionally a validation file (which may be the same
// file with other columns, as benchmark files ship both sets). Preprocessing
// (preprocess.h) is applied to estimation and validation data alike: a
// manifest's `preprocessing:` block, with each field given on the command line
// overriding the manifest's value.

#include <string>
#include <vector>

#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/data/preprocess.h"

namespace ugv {

struct DataSource {
  std::string path;  ///< dataset.yaml, *.csv or *.mat
  std::vector<std::string> inputs;
  std::vector<std::string> outputs;
  double sample_time_s = 0.0;  ///< required for CSV / .mat
  std::string val_path;
  std::vector<std::string> val_inputs;   ///< default: `inputs`
  std::vector<std::string> val_outputs;  ///< default: `outputs`
  /// For a CSV / .mat source it applies as is; for a manifest, a field
  /// replaces the manifest's value only when `preprocess_given` says so.
  Preprocessing preprocess;
  struct Given {
    bool detrend = false;
    bool lowpass_hz = false;
    bool clip_outliers = false;
  } preprocess_given;
  /// What error messages call the settings above: by default their field
  /// names; a front end gives its own (the CLI its flags, data_flags.h).
  struct Names {
    std::string path = "path", inputs = "inputs", outputs = "outputs",
                sample_time_s = "sample_time_s", val_path = "val_path", val_inputs = "val_inputs",
                val_outputs = "val_outputs", detrend = "detrend", lowpass_hz = "lowpass_hz",
                clip_outliers = "clip_outliers";
  } names;
};

/// Loads and preprocesses estimation and (possibly empty) validation data;
/// RoleSplit::preprocessing says what was applied. Throws InputError naming
/// the setting (DataSource::names) or file for missing columns, a missing
/// sample time, settings that do not apply, or a preprocessing value out of
/// range (a negative number, a cutoff at or above the Nyquist frequency 0.5 / Ts).
RoleSplit LoadDataSource(const DataSource& src);

/// Data already in memory (arrays handed over by another program): estimation
/// and (possibly empty) validation datasets treated as LoadDataSource treats a
/// CSV / .mat source: the preprocessing values checked against the sample time,
/// applied to both, and gross outliers refused (RejectGrossOutliers, naming the
/// data as `names.path` and `names.val_path`). Throws InputError, naming the
/// setting (DataSource::names), for validation data with other channels or
/// another sample time than the estimation data.
RoleSplit PrepareDataSource(Dataset estimation, Dataset validation, const Preprocessing& p,
                            const DataSource::Names& names = {});

}  // namespace ugv
