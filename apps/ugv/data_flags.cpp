// The data flags of `ugv identify` and `ugv validate`.

#include "data_flags.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

#include "command.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/preprocess.h"

namespace ugv::cli {

DataSource DataFlags::Resolve() const {
  DataSource s = source;
  s.inputs = SplitNameList(inputs, "--inputs");
  s.outputs = SplitNameList(outputs, "--outputs");
  s.val_inputs = SplitNameList(val_inputs, "--val-inputs");
  s.val_outputs = SplitNameList(val_outputs, "--val-outputs");
  // Errors about the data name the flags that gave it.
  s.names = {"--data",       "--inputs",      "--outputs", "--ts",      "--val-data",
             "--val-inputs", "--val-outputs", "--detrend", "--lowpass", "--clip-outliers"};
  return s;
}

void AddDataFlags(CLI::App& app, DataFlags& f) {
  app.add_option("--data", f.source.path, "dataset.yaml manifest, or a CSV / .mat file")
      ->required();
  app.add_option("--inputs", f.inputs, "Input columns COL[,COL] (CSV / .mat)");
  app.add_option("--outputs", f.outputs, "Output columns COL[,COL] (CSV / .mat)");
  app.add_option("--ts", f.source.sample_time_s, "Sample time in seconds (CSV / .mat)");
  app.add_option("--val-data", f.source.val_path,
                 "Validation file (may be the --data file with other columns)");
  app.add_option("--val-inputs", f.val_inputs, "Validation input columns (default: --inputs)");
  app.add_option("--val-outputs", f.val_outputs, "Validation output columns (default: --outputs)");
  // Preprocessing (src/ugv/sysid/data/preprocess.h). Each validator runs only for a
  // flag that was given and marks it, so that it overrides the manifest's
  // `preprocessing:` value and an absent flag does not.
  DataSource& d = f.source;
  app.add_option("--detrend", d.preprocess.detrend,
                 "Remove each experiment's mean (constant) or least-squares line (linear) from "
                 "every channel, last step (default: none, or the manifest's)")
      ->type_name("none|constant|linear")
      ->transform(CLI::Validator(
          [&d](std::string& word) -> std::string {
            for (auto m : {Preprocessing::Detrend::kNone, Preprocessing::Detrend::kConstant,
                           Preprocessing::Detrend::kLinear})
              if (word == ToString(m)) {
                word = std::to_string(static_cast<int>(m));  // what CLI11 parses into the enum
                d.preprocess_given.detrend = true;
                return "";
              }
            return fmt::format("'{}' is not one of none, constant, linear", word);
          },
          "", "detrend"));
  app.add_option("--lowpass", d.preprocess.lowpass_hz,
                 "Zero-phase 2nd-order Butterworth low-pass of every channel (forward-backward), "
                 "cutoff below 0.5/Ts, after clipping (0: off; default: the manifest's)")
      ->type_name("HZ")
      ->each([&d](const std::string&) { d.preprocess_given.lowpass_hz = true; });
  app.add_option("--clip-outliers", d.preprocess.clip_outliers,
                 "Clip every channel to median +- K * 1.4826 MAD per experiment, first step "
                 "(0: off; default: the manifest's)")
      ->type_name("K")
      ->each([&d](const std::string&) { d.preprocess_given.clip_outliers = true; });
}

void CheckOutputFile(const std::string& path, const std::string& flag) {
  if (path.empty()) throw InputError(fmt::format("{}: the file name is empty", flag));
  if (std::filesystem::is_directory(path))
    throw InputError(fmt::format("{} {}: is a directory, not a file", flag, path));
  if (const auto parent = std::filesystem::path(path).parent_path();
      !parent.empty() && !std::filesystem::is_directory(parent))
    throw InputError(
        fmt::format("{} {}: the directory {} does not exist", flag, path, parent.string()));
}

void WarnGeneralisation(const std::string& command, const DatasetMetrics& estimation,
                        const DatasetMetrics& held_out, const std::string& held_out_name) {
  for (const std::string& w : GeneralisationWarnings(estimation, held_out, held_out_name))
    std::fprintf(stderr, "ugv %s: warning: %s\n", command.c_str(), w.c_str());
}

void WarnDiverged(const std::string& command, const DatasetMetrics& m,
                  const std::string& data_name) {
  for (const auto& name : DivergedOutputs(m))
    std::fprintf(stderr,
                 "ugv %s: warning: the free run of output '%s' on the %s data diverged (left 10x "
                 "the estimation output range)\n",
                 command.c_str(), name.c_str(), data_name.c_str());
  for (const auto& name : DivergedHeldOutputs(m))
    std::fprintf(stderr,
                 "ugv %s: warning: the free run with held inputs (as the plant runs the model) of "
                 "output '%s' on the %s data diverged (left 10x the estimation output range)\n",
                 command.c_str(), name.c_str(), data_name.c_str());
}

void WarnAboutFit(const std::string& command, const DatasetMetrics& estimation,
                  const DatasetMetrics* validation) {
  WarnDiverged(command, estimation, "estimation");
  if (!validation) return;
  WarnDiverged(command, *validation, "validation");
  WarnGeneralisation(command, estimation, *validation, "validation");
}

}  // namespace ugv::cli
