#pragma once
// The thesis's data-collection protocol (§2.3, docs/data.md) run on the digital
// twin: constant-PWM experiments (plateaus at several levels, both signs,
// equal and unequal left/right) and joystick experiments (an operator's
// band-limited stick motion mixed into left/right PWM). Each experiment starts
// from rest and is logged at the sample time exactly as the firmware logs:
// row k holds the PWM applied from t_k on and the wheel speeds the encoders
// measured over [t_{k-1}, t_k].

#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ugv/model/twin.h"

namespace ugv {

struct RecordingProtocol {
  double sample_time_s = 0.1;
  int samples_per_experiment = 2400;
  int constant_estimation = 4;
  int constant_validation = 1;
  int joystick_estimation = 4;
  int joystick_validation = 2;
  /// Every command scaled by max_pwm_us / 20000 (rounded to whole us): the same
  /// protocol confined to |PWM| <= max_pwm_us, in (0, 20000].
  double max_pwm_us = 20000.0;
};

struct RecordedExperiment {
  std::string name;
  std::string kind;  ///< "constant-pwm" or "joystick"
  bool validation = false;
  std::vector<double> time_s, pwm_left_us, pwm_right_us, omega_left_rad_s, omega_right_rad_s;
};

/// One experiment of the protocol before it is run: the PWM commands, one per sample
/// (row k is applied from t_k on), and the seed of the twin's noise for it.
struct PlannedExperiment {
  std::string name;
  std::string kind;  ///< "constant-pwm" or "joystick"
  bool validation = false;
  std::vector<std::pair<double, double>> pwm_us;  ///< (left, right)
  std::uint64_t twin_seed = 0;
};

/// The protocol's experiments and commands; deterministic for (seed, protocol). The
/// same plan drives the twin (RunRecordingProtocol) and a firmware (`ugv record --firmware`).
std::vector<PlannedExperiment> PlanRecording(std::uint64_t seed, const RecordingProtocol& protocol);

/// Runs the protocol; deterministic for (params, seed, protocol). Once `*stop`
/// is set it returns early (what it returns is then incomplete).
std::vector<RecordedExperiment> RunRecordingProtocol(const TwinParams& params, std::uint64_t seed,
                                                     const RecordingProtocol& protocol = {},
                                                     const std::atomic<bool>* stop = nullptr);

/// Writes one CSV per experiment (columns time_s, pwm_left_us, pwm_right_us,
/// omega_left_rad_s, omega_right_rad_s) and DIR/dataset.yaml, the directory
/// written whole (WriteDatasetDir: swapped in at once); refuses to replace an
/// existing dataset unless `overwrite`.
void WriteRecording(const std::string& dir, const std::vector<RecordedExperiment>& experiments,
                    const TwinParams& params, std::uint64_t seed, const RecordingProtocol& protocol,
                    bool overwrite = false);

/// SplitMix64: derives independent sub-seeds from one seed.
std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream);

}  // namespace ugv
