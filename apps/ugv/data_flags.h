#pragma once
// The data flags shared by `ugv identify` and `ugv validate`: where the data
// comes from (manifest, or CSV / .mat columns and a validation file) and its
// preprocessing.

#include <CLI/CLI.hpp>
#include <string>

#include "ugv/sysid/data/data_source.h"
#include "ugv/sysid/metrics/metrics.h"

namespace ugv::cli {

struct DataFlags {
  DataSource source;
  std::string inputs, outputs, val_inputs, val_outputs;  ///< comma-separated column lists
  /// `source` with the column lists split.
  DataSource Resolve() const;
};

/// Adds --data (required), --inputs, --outputs, --ts, --val-data, --val-inputs,
/// --val-outputs, --detrend, --lowpass and --clip-outliers.
void AddDataFlags(CLI::App& app, DataFlags& flags);

/// Throws InputError naming `flag` unless a file can be written at `path`: a
/// name, not a directory, in a directory that exists (checked before long work).
void CheckOutputFile(const std::string& path, const std::string& flag);

/// The warnings of a model's report: diverged free runs on the estimation and
/// (if given) validation data, and a validation error far above the estimation one.
void WarnAboutFit(const std::string& command, const DatasetMetrics& estimation,
                  const DatasetMetrics* validation);

/// One stderr warning per output whose free run on `held_out_name` data is
/// more than kGeneralisationWarnRatio times worse than on the estimation data.
void WarnGeneralisation(const std::string& command, const DatasetMetrics& estimation,
                        const DatasetMetrics& held_out, const std::string& held_out_name);

/// One stderr warning per output whose free run on `data_name` data diverged.
void WarnDiverged(const std::string& command, const DatasetMetrics& m,
                  const std::string& data_name);

}  // namespace ugv::cli
