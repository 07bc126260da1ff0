#include "ugv/sim/uncertainty.h"

#include <fmt/format.h>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

Range ReadRange(const YamlMap& y, const std::string& key, Range fallback) {
  if (!y.Has(key)) {
    y.Number(key, 0.0);  // marks the key as read
    return fallback;
  }
  const std::vector<double> v = y.Numbers(key);
  if (v.size() != 2)
    throw InputError(fmt::format("{}: '{}' must be a list [lo, hi]", y.where(), key));
  if (v[0] > v[1])
    throw InputError(fmt::format("{}: '{}' has lo {} > hi {}", y.where(), key, v[0], v[1]));
  return {v[0], v[1]};
}

double Draw(Range r, Rng& rng) { return r.lo == r.hi ? r.lo : rng.Uniform(r.lo, r.hi); }

}  // namespace

bool UncertaintySample::IsNominal() const {
  return gain_left == 1.0 && gain_right == 1.0 && dead_zone_us == 0.0 && friction_scale == 1.0 &&
         slip == 0.0 && track_width_scale == 1.0 && traction_scale == 1.0 &&
         wheel_speed_noise_rad_s == 0.0;
}

void ValidateUncertainty(const UncertaintySpec& s, const std::string& where) {
  auto bad = [&](const std::string& what) { throw InputError(fmt::format("{}: {}", where, what)); };
  if (!(s.motor_gain_fraction >= 0 && s.motor_gain_fraction < 1))
    bad("motor_gain_fraction must be in [0, 1)");
  if (!(s.dead_zone_us.lo >= 0)) bad("dead_zone_us must be >= 0");
  if (!(s.friction_scale.lo > 0)) bad("friction_scale must be > 0");
  if (!(s.slip_fraction.lo >= 0 && s.slip_fraction.hi < 1)) bad("slip_fraction must be in [0, 1)");
  if (!(s.track_width_scale.lo > 0)) bad("track_width_scale must be > 0");
  if (!(s.traction_scale.lo > 0)) bad("traction_scale must be > 0");
  if (!(s.wheel_speed_noise_rad_s >= 0)) bad("wheel_speed_noise_rad_s must be >= 0");
}

UncertaintySpec LoadUncertainty(const std::string& path) {
  const YamlMap y(LoadYamlFile(path), path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(
        fmt::format("{}: unsupported uncertainty version {} (expected 1)", path, version));
  UncertaintySpec s;
  s.motor_gain_fraction = y.Number("motor_gain_fraction", s.motor_gain_fraction);
  s.dead_zone_us = ReadRange(y, "dead_zone_us", s.dead_zone_us);
  s.friction_scale = ReadRange(y, "friction_scale", s.friction_scale);
  s.slip_fraction = ReadRange(y, "slip_fraction", s.slip_fraction);
  s.track_width_scale = ReadRange(y, "track_width_scale", s.track_width_scale);
  s.traction_scale = ReadRange(y, "traction_scale", s.traction_scale);
  s.wheel_speed_noise_rad_s = y.Number("wheel_speed_noise_rad_s", s.wheel_speed_noise_rad_s);
  y.RejectUnknownKeys();
  ValidateUncertainty(s, path);
  return s;
}

UncertaintySample DrawUncertainty(const UncertaintySpec& spec, Rng& rng) {
  UncertaintySample s;
  const Range gain{1.0 - spec.motor_gain_fraction, 1.0 + spec.motor_gain_fraction};
  s.gain_left = Draw(gain, rng);
  s.gain_right = Draw(gain, rng);
  s.dead_zone_us = Draw(spec.dead_zone_us, rng);
  s.friction_scale = Draw(spec.friction_scale, rng);
  s.slip = Draw(spec.slip_fraction, rng);
  s.track_width_scale = Draw(spec.track_width_scale, rng);
  s.traction_scale = Draw(spec.traction_scale, rng);
  s.wheel_speed_noise_rad_s = spec.wheel_speed_noise_rad_s;
  return s;
}

TwinParams ApplyToTwin(TwinParams p, const UncertaintySample& s) {
  for (TwinSideParams* side : {&p.left, &p.right}) {
    side->stiction_n_m *= s.friction_scale;
    side->coulomb_friction_n_m *= s.friction_scale;
  }
  p.traction_coefficient *= s.traction_scale;
  return p;
}

}  // namespace ugv
