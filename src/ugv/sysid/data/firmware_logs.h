#pragma once
// Identification datasets from the firmware's own logs (docs/data.md, "From the
// firmware's logs"): the storage's sensors_NNNN.csv and actuation_NNNN.csv
// (docs/firmware.md, "Storage and logger"; 100 Hz each, time since boot) are
// joined on time and resampled to the sample time with the convention of `ugv
// record`: row k holds the PWM applied from t_k on (the last actuation record at
// or before t_k) and the wheel speeds measured over (t_{k-1}, t_k] (the mean of
// the encoder speeds logged in that interval — each is a count difference over
// its own period, so the mean is the count difference over the interval).
//
// Experiments are the stretches in which the robot was driven: armed, in
// SYS_RUN_AUTO or SYS_RUN_MANUAL. A mode change, a disarm, a gap longer than
// max_gap_s in either log, or a restart of the firmware (its time going back)
// ends one. Stretches shorter than min_duration_s are left out (and reported).
// Roles: every validation_every-th experiment is validation, the others
// estimation, unless named in `roles`.
//
// A last line cut short (the firmware was killed mid-write) is skipped and
// reported; any other malformed line is an error naming the file and line.

#include <map>
#include <string>
#include <vector>

#include "ugv/sysid/data/manifest.h"

namespace ugv {

struct FirmwareLogImportOptions {
  double sample_time_s = 0.1;
  double max_gap_s = 0.25;
  double min_duration_s = 2.0;
  int validation_every = 4;                     ///< 0: every experiment is for estimation
  std::map<std::string, ExperimentRole> roles;  ///< by experiment name; overrides the rule
};

/// An experiment recorded by or through a firmware (imported from its logs, or
/// recorded from its telemetry by `ugv record --firmware`).
struct FirmwareExperiment {
  std::string name;  ///< "auto_01", "manual_02", ... (numbered in time order)
  std::string mode;  ///< "auto" or "manual"
  std::string kind;  ///< the manifest's kind: "firmware-auto", "constant-pwm", ...
  ExperimentRole role = ExperimentRole::kEstimation;
  std::vector<double> time_s;           ///< from 0 at the experiment's start
  std::vector<double> firmware_time_s;  ///< the firmware's time since boot
  std::vector<double> pwm_left_us, pwm_right_us, omega_left_rad_s, omega_right_rad_s;
};

struct FirmwareLogImport {
  std::vector<FirmwareExperiment> experiments;
  std::vector<std::string> files;  ///< the log files read, in order
  std::vector<std::string> notes;  ///< what was left out and why (one line each)
};

/// Reads the logs of a storage directory; throws InputError naming the file and
/// line of a malformed record, or the directory when it holds no logs or nothing
/// was driven in them.
FirmwareLogImport ImportFirmwareLogs(const std::string& storage_dir,
                                     const FirmwareLogImportOptions& options = {});

/// One logged wheel-speed sample: each speed is the count difference over the
/// period since the previous sample (an encoder's mean speed over that period).
struct WheelSpeedLogRecord {
  double t_s = 0.0, left_rad_s = 0.0, right_rad_s = 0.0;
};
/// One logged motor command, applied from t_s on. `mode` names what the robot was
/// doing ("auto", "manual", ...): consecutive driven commands of one mode make a
/// stretch; empty = not driven (disarmed, safe, a failsafe).
struct CommandLogRecord {
  double t_s = 0.0, left_us = 0.0, right_us = 0.0;
  std::string mode;
};

/// The join, resampling, split and roles of ImportFirmwareLogs for records from
/// any other source (a rosbag, ...), each list in the order it was logged (a time
/// going back is a restart). Experiments are named MODE_NN, of kind
/// kind_prefix + MODE. Throws InputError naming `source` when nothing was driven.
FirmwareLogImport ExperimentsFromRecords(const std::vector<WheelSpeedLogRecord>& wheels,
                                         const std::vector<CommandLogRecord>& commands,
                                         const FirmwareLogImportOptions& options,
                                         const std::string& source, const std::string& kind_prefix);

/// Writes the experiments as a dataset (one CSV each, columns time_s,
/// pwm_left_us, pwm_right_us, omega_left_rad_s, omega_right_rad_s,
/// firmware_time_s, and DIR/dataset.yaml with the import's provenance). Refuses to
/// replace an existing dataset.yaml unless `overwrite`.
void WriteImportedDataset(const std::string& dir, const FirmwareLogImport& import,
                          const FirmwareLogImportOptions& options, const std::string& source,
                          bool overwrite);

/// The dataset writer behind WriteImportedDataset: the same CSV columns, the
/// experiments' kinds, and `provenance_yaml` (top-level YAML blocks) in the
/// manifest; the directory is written whole (WriteDatasetDir).
void WriteFirmwareDataset(const std::string& dir,
                          const std::vector<FirmwareExperiment>& experiments, double sample_time_s,
                          const std::string& provenance_yaml, bool overwrite);

/// A YAML double-quoted scalar of `s` (for provenance blocks).
std::string YamlQuoted(const std::string& s);

}  // namespace ugv
