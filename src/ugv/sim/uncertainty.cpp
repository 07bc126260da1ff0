#include "ugv/sim/uncertainty.h"

#include <fmt/format.h>

#include "ugv/core/error.h"
#include "ugv/core/parameter_table.h"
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

// The values a spec accepts: beyond these the draw is no longer a robot (a dead band
// above the PWM full scale, a track ten times as wide, a noise far above the fastest
// wheel speed) and every run would only report a plant fault.
struct UncertaintyBound {
  const char* key;
  ParameterRange range;
};
const UncertaintyBound kBounds[] = {
    {"motor_gain_fraction", {0.0, 1.0, false, true}},
    {"dead_zone_us", {0.0, 20000.0}},  // the PWM full scale (plant.h)
    {"friction_scale", LeftOpenInterval(0.0, 10.0)},
    {"slip_fraction", {0.0, 1.0, false, true}},
    {"track_width_scale", LeftOpenInterval(0.0, 3.0)},
    {"traction_scale", LeftOpenInterval(0.0, 10.0)},
    {"wheel_speed_noise_rad_s", {0.0, 100.0}},  // rad/s; the tracks' motors peak near 15
};

const ParameterRange& BoundOf(const std::string& key) {
  for (const UncertaintyBound& b : kBounds)
    if (key == b.key) return b.range;
  UGV_DEMAND(false);
  return kBounds[0].range;
}

void CheckValue(const std::string& where, const std::string& key, double v) {
  const ParameterRange& r = BoundOf(key);
  if (!r.Contains(v))
    throw InputError(fmt::format("{}: {} = {:g} is out of range ({})", where, key, v, r.Text()));
}

void CheckRange(const std::string& where, const std::string& key, Range v) {
  CheckValue(where, key, v.lo);
  CheckValue(where, key, v.hi);
}

// "FILE (line N)" for `key` of the mapping `y` (the mapping's line when absent).
std::string KeyWhere(const YamlMap& y, const std::string& key) {
  return fmt::format("{} (line {})", y.where(), y.Line(key));
}

}  // namespace

bool UncertaintySample::IsNominal() const {
  return gain_left == 1.0 && gain_right == 1.0 && dead_zone_us == 0.0 && friction_scale == 1.0 &&
         slip == 0.0 && track_width_scale == 1.0 && traction_scale == 1.0 &&
         wheel_speed_noise_rad_s == 0.0;
}

void ValidateUncertainty(const UncertaintySpec& s, const std::string& where) {
  CheckValue(where, "motor_gain_fraction", s.motor_gain_fraction);
  CheckRange(where, "dead_zone_us", s.dead_zone_us);
  CheckRange(where, "friction_scale", s.friction_scale);
  CheckRange(where, "slip_fraction", s.slip_fraction);
  CheckRange(where, "track_width_scale", s.track_width_scale);
  CheckRange(where, "traction_scale", s.traction_scale);
  CheckValue(where, "wheel_speed_noise_rad_s", s.wheel_speed_noise_rad_s);
}

UncertaintySpec LoadUncertainty(const std::string& path) {
  const YamlMap y(LoadYamlFile(path), path);
  const int version = y.Integer("version");
  if (version != 1)
    throw InputError(
        fmt::format("{}: unsupported uncertainty version {} (expected 1)", path, version));
  UncertaintySpec s;
  s.motor_gain_fraction = y.Number("motor_gain_fraction", s.motor_gain_fraction);
  CheckValue(KeyWhere(y, "motor_gain_fraction"), "motor_gain_fraction", s.motor_gain_fraction);
  const auto range = [&](const char* key, Range fallback) {
    const Range r = ReadRange(y, key, fallback);
    CheckRange(KeyWhere(y, key), key, r);
    return r;
  };
  s.dead_zone_us = range("dead_zone_us", s.dead_zone_us);
  s.friction_scale = range("friction_scale", s.friction_scale);
  s.slip_fraction = range("slip_fraction", s.slip_fraction);
  s.track_width_scale = range("track_width_scale", s.track_width_scale);
  s.traction_scale = range("traction_scale", s.traction_scale);
  s.wheel_speed_noise_rad_s = y.Number("wheel_speed_noise_rad_s", s.wheel_speed_noise_rad_s);
  CheckValue(KeyWhere(y, "wheel_speed_noise_rad_s"), "wheel_speed_noise_rad_s",
             s.wheel_speed_noise_rad_s);
  y.RejectUnknownKeys();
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
