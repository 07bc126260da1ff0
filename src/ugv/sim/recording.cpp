#include "ugv/sim/recording.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/core/yaml_io.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {

std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

namespace {

constexpr double kPwmMax_us = 20000.0;

// Plateaus of constant PWM, 6-15 s each, returning to rest now and then.
std::vector<std::pair<double, double>> ConstantPwmProfile(Rng& rng, int samples, double ts) {
  static constexpr double kLevels_us[] = {2000,  3500,  5000,  6500,  8000,
                                          10000, 12500, 15000, 17500, 20000};
  std::vector<std::pair<double, double>> u;
  while (static_cast<int>(u.size()) < samples) {
    const int hold = static_cast<int>(std::round(rng.Uniform(6.0, 15.0) / ts));
    double left = 0.0, right = 0.0;
    const double kind = rng.Uniform();
    if (kind < 0.12) {
      // rest
    } else {
      const double sign = rng.Uniform() < 0.65 ? 1.0 : -1.0;
      const double level = kLevels_us[rng.UniformInt(0, 9)];
      left = right = sign * level;
      if (kind > 0.55) {  // unequal sides: one side at another level, sometimes opposite
        const double other =
            kLevels_us[rng.UniformInt(0, 9)] * (rng.Uniform() < 0.8 ? sign : -sign);
        (rng.Uniform() < 0.5 ? left : right) = other;
      }
    }
    for (int k = 0; k < hold; ++k) u.emplace_back(left, right);
  }
  u.resize(static_cast<std::size_t>(samples));
  return u;
}

// An operator's stick: a target (throttle, steer) held 1-4 s, sometimes
// released to zero, followed by a hand with ~0.35 s lag.
std::vector<std::pair<double, double>> JoystickProfile(Rng& rng, int samples, double ts) {
  std::vector<std::pair<double, double>> u;
  double throttle = 0.0, steer = 0.0, target_t = 0.0, target_s = 0.0;
  int until = 0;
  const double alpha = 1.0 - std::exp(-ts / 0.35);
  for (int k = 0; k < samples; ++k) {
    if (k >= until) {
      until = k + static_cast<int>(std::round(rng.Uniform(1.0, 4.0) / ts));
      if (rng.Uniform() < 0.15) {
        target_t = target_s = 0.0;
      } else {
        target_t = rng.Uniform() < 0.75 ? rng.Uniform(0.1, 0.9) : -rng.Uniform(0.1, 0.7);
        target_s = rng.Uniform() < 0.4 ? 0.0 : rng.Uniform(-0.5, 0.5);
      }
    }
    throttle += alpha * (target_t - throttle);
    steer += alpha * (target_s - steer);
    const double left = std::clamp(throttle - steer, -1.0, 1.0) * kPwmMax_us;
    const double right = std::clamp(throttle + steer, -1.0, 1.0) * kPwmMax_us;
    u.emplace_back(std::round(left), std::round(right));
  }
  return u;
}

}  // namespace

std::vector<PlannedExperiment> PlanRecording(std::uint64_t seed,
                                             const RecordingProtocol& protocol) {
  if (!(protocol.sample_time_s > 0.0)) throw InputError("recording sample time must be > 0");
  if (protocol.samples_per_experiment < 10)
    throw InputError("recording needs >= 10 samples per experiment");
  if (!(protocol.max_pwm_us > 0.0 && protocol.max_pwm_us <= kPwmMax_us))
    throw InputError(
        fmt::format("recording max_pwm_us {} must be in (0, {}]", protocol.max_pwm_us, kPwmMax_us));
  struct Plan {
    std::string kind;
    bool validation;
    int index;
  };
  std::vector<Plan> plans;
  for (int i = 0; i < protocol.constant_estimation + protocol.constant_validation; ++i)
    plans.push_back({"constant-pwm", i >= protocol.constant_estimation, i + 1});
  for (int i = 0; i < protocol.joystick_estimation + protocol.joystick_validation; ++i)
    plans.push_back({"joystick", i >= protocol.joystick_estimation, i + 1});

  std::vector<PlannedExperiment> out;
  std::uint64_t stream = 0;
  for (const Plan& plan : plans) {
    ++stream;
    Rng profile_rng(MixSeed(seed, 2 * stream));
    const double ts = protocol.sample_time_s;
    const int n = protocol.samples_per_experiment;
    PlannedExperiment e;
    e.name = fmt::format("{}_{:02d}", plan.kind == "joystick" ? "joystick" : "const", plan.index);
    e.kind = plan.kind;
    e.validation = plan.validation;
    e.pwm_us = plan.kind == "joystick" ? JoystickProfile(profile_rng, n, ts)
                                       : ConstantPwmProfile(profile_rng, n, ts);
    if (protocol.max_pwm_us != kPwmMax_us)
      for (auto& [l, r] : e.pwm_us) {
        l = std::round(l * protocol.max_pwm_us / kPwmMax_us);
        r = std::round(r * protocol.max_pwm_us / kPwmMax_us);
      }
    e.twin_seed = MixSeed(seed, 2 * stream + 1);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<RecordedExperiment> RunRecordingProtocol(const TwinParams& params, std::uint64_t seed,
                                                     const RecordingProtocol& protocol,
                                                     const std::atomic<bool>* stop) {
  std::vector<RecordedExperiment> out;
  auto stopped = [stop] { return stop != nullptr && stop->load(); };
  const double ts = protocol.sample_time_s;
  for (const PlannedExperiment& plan : PlanRecording(seed, protocol)) {
    DevastatorTwin twin(params, plan.twin_seed);
    const auto& profile = plan.pwm_us;
    RecordedExperiment e;
    e.name = plan.name;
    e.kind = plan.kind;
    e.validation = plan.validation;
    for (std::size_t k = 0; k < profile.size(); ++k) {
      if (k % 1024 == 0 && stopped()) return out;
      if (k > 0) twin.Step(profile[k - 1].first, profile[k - 1].second, ts);
      e.time_s.push_back(static_cast<double>(k) * ts);
      e.pwm_left_us.push_back(profile[k].first);
      e.pwm_right_us.push_back(profile[k].second);
      e.omega_left_rad_s.push_back(twin.sensors().encoder_speed.left_rad_s);
      e.omega_right_rad_s.push_back(twin.sensors().encoder_speed.right_rad_s);
    }
    out.push_back(std::move(e));
  }
  return out;
}

void WriteRecording(const std::string& dir, const std::vector<RecordedExperiment>& experiments,
                    const TwinParams& params, std::uint64_t seed, const RecordingProtocol& protocol,
                    bool overwrite) {
  namespace fs = std::filesystem;
  WriteDatasetDir(dir, overwrite, "overwriting it must be asked for", [&](const std::string& to) {
    Manifest m;
    m.sample_time_s = protocol.sample_time_s;
    m.time_column = "time_s";
    m.inputs = {{"pwm_left_us", "us"}, {"pwm_right_us", "us"}};
    m.outputs = {{"omega_left_rad_s", "rad/s"}, {"omega_right_rad_s", "rad/s"}};
    m.has_seed = true;
    m.seed = seed;
    for (const auto& e : experiments) {
      const std::string file = e.name + ".csv";
      WriteCsv((fs::path(to) / file).string(),
               {"time_s", "pwm_left_us", "pwm_right_us", "omega_left_rad_s", "omega_right_rad_s"},
               {e.time_s, e.pwm_left_us, e.pwm_right_us, e.omega_left_rad_s, e.omega_right_rad_s},
               {3, 0, 0, 6, 6});
      m.experiments.push_back(
          {e.name, file, e.validation ? ExperimentRole::kValidation : ExperimentRole::kEstimation,
           e.kind});
    }
    m.extra_yaml = fmt::format(
        "protocol:\n  generator: ugv record\n  samples_per_experiment: {}\n  constant_estimation: "
        "{}\n"
        "  constant_validation: {}\n  joystick_estimation: {}\n  joystick_validation: {}\n{}"
        "twin:\n{}",
        protocol.samples_per_experiment, protocol.constant_estimation, protocol.constant_validation,
        protocol.joystick_estimation, protocol.joystick_validation,
        protocol.max_pwm_us != kPwmMax_us ? fmt::format("  max_pwm_us: {}\n", protocol.max_pwm_us)
                                          : std::string(),
        TwinParamsToYaml(params, 2));
    return m;
  });
}

}  // namespace ugv
