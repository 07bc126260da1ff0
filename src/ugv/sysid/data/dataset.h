#pragma once
// Multi-experiment input/output data, like MATLAB's iddata (docs/data.md): named,
// unit-carrying channels, one sample time, and experiments kept apart so that
// no regressor ever reaches across an experiment boundary.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace ugv {

struct Channel {
  std::string name;
  std::string unit;
  /// What the channel measures where a model can use it (ChannelQuantities):
  /// "position" (its time derivative is a state of the system); empty: unstated.
  std::string quantity = {};
};

/// The values of Channel::quantity a manifest or model file may state.
inline const char* const kChannelQuantities[] = {"position"};
/// Throws InputError naming `where` unless `q` is empty or one of kChannelQuantities.
void CheckChannelQuantity(const std::string& q, const std::string& where);

struct Experiment {
  std::string name;
  Eigen::MatrixXd u;  ///< N x nu inputs, one row per sample
  Eigen::MatrixXd y;  ///< N x ny outputs
  double start_time_s = 0.0;
  std::string kind;  ///< free text, e.g. "constant-pwm", "joystick"
  Eigen::Index samples() const { return u.rows(); }
};

class Dataset {
 public:
  Dataset() = default;
  Dataset(double sample_time_s, std::vector<Channel> inputs, std::vector<Channel> outputs);

  double sample_time_s() const { return sample_time_s_; }
  const std::vector<Channel>& inputs() const { return inputs_; }
  const std::vector<Channel>& outputs() const { return outputs_; }
  int nu() const { return static_cast<int>(inputs_.size()); }
  int ny() const { return static_cast<int>(outputs_.size()); }
  const std::vector<Experiment>& experiments() const { return experiments_; }
  std::vector<Experiment>& mutable_experiments() { return experiments_; }
  Eigen::Index TotalSamples() const;
  bool empty() const { return experiments_.empty(); }

  /// Adds an experiment; throws InputError if its sizes do not match the
  /// channels or it holds a non-finite value.
  void Add(Experiment e);

  /// Samples [first, first + count) of every experiment (clipped to its length).
  Dataset Trim(Eigen::Index first, Eigen::Index count) const;
  /// Splits every experiment at fraction f of its length: (head, tail).
  std::pair<Dataset, Dataset> SplitByFraction(double f) const;
  /// Keeps every `factor`-th sample after averaging each block of `factor`
  /// samples (a boxcar anti-alias filter); the sample time grows by `factor`.
  Dataset Decimate(int factor) const;
  /// Experiments whose names are listed, in that order.
  Dataset SelectExperiments(const std::vector<std::string>& names) const;
  /// One-line summary per experiment (samples, ranges), for the CLI.
  std::string Summary() const;

 private:
  double sample_time_s_ = 0.0;
  std::vector<Channel> inputs_;
  std::vector<Channel> outputs_;
  std::vector<Experiment> experiments_;
};

/// Builds one experiment from selected CSV columns. If `time_column` is not
/// empty, it must be strictly increasing with steps equal to `sample_time_s`
/// (relative tolerance 1e-3); otherwise samples are taken as regular.
Experiment ExperimentFromCsv(const std::string& path, const std::vector<std::string>& inputs,
                             const std::vector<std::string>& outputs, double sample_time_s,
                             const std::string& time_column = "");

/// The largest .mat file read (as for CSV files, src/ugv/core/csv.h); like every
/// input it must be a regular file (src/ugv/core/files.h).
inline constexpr unsigned long long kMaxMatFileBytes = 1ull << 30;

/// Builds one experiment from numeric variables of a MATLAB .mat file (v5 or
/// v7.3, through matio). Each name is a vector variable, or `VAR:J` for the
/// J-th column (1-based) of a matrix. All selected vectors must have one length.
Experiment ExperimentFromMat(const std::string& path, const std::vector<std::string>& inputs,
                             const std::vector<std::string>& outputs);

/// Refuses a channel holding a value more than 1e6 robust spreads (1.4826 MAD)
/// from its median: a logging glitch or a unit error that would dominate any
/// fit (1e20 among values near 1). Channels whose MAD is 0 (steps, sparse
/// pulses) are not judged. The message names `where`, the channel, the
/// experiment and the sample, and points to clipping by `clip_setting` (what
/// the caller calls Preprocessing::clip_outliers).
void RejectGrossOutliers(const Dataset& d, const std::string& where,
                         const std::string& clip_setting = "clip_outliers");

}  // namespace ugv
