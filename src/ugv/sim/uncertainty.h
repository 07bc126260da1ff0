#pragma once
// Plant and sensor uncertainty for Monte-Carlo robustness runs (docs/simulation.md).
//
// A spec gives ranges; a sample is one draw. How a sample acts on the plant:
//   motor gain   per side, multiplies the PWM reaching the motor (the gain of the
//                PWM -> armature-voltage path); both plants.
//   dead zone    identified plants: an extra PWM dead band (|u| < dz -> 0);
//                twin: stiction and Coulomb friction scaled (TwinParams), which
//                moves its break-away PWM.
//   slip         identified plants: the ground moves the robot by (1 - slip) of
//                the track speed (the same on both tracks: a per-side difference
//                would be an unobservable heading drift for odometry, a
//                navigation error rather than a control one) and turns it with an effective track
//                width B * track_width_scale while odometry assumes the nominal geometry; twin:
//                traction coefficient scaled (TwinParams).
//   sensor noise Gaussian noise on the measured wheel speeds used by odometry
//                (the twin keeps its own encoder quantisation and IMU noise on top).

#include <cstdint>
#include <string>

#include "ugv/core/rng.h"
#include "ugv/model/twin.h"

namespace ugv {

struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

struct UncertaintySpec {
  double motor_gain_fraction = 0.20;   ///< per-side gain uniform in [1 - x, 1 + x], 0 <= x < 1
  Range dead_zone_us{0.0, 800.0};      ///< extra PWM dead band (identified plants), >= 0
  Range friction_scale{0.8, 1.25};     ///< twin stiction/Coulomb scale, > 0
  Range slip_fraction{0.0, 0.10};      ///< longitudinal track slip (identified plants), in [0, 1)
  Range track_width_scale{1.0, 1.15};  ///< effective / nominal track width (identified plants), > 0
  Range traction_scale{0.7, 1.0};      ///< twin traction coefficient scale, > 0
  double wheel_speed_noise_rad_s = 0.2;  ///< 1-sigma noise on measured wheel speeds, >= 0
};

/// One draw of the uncertain quantities. The default is the nominal plant (no change).
struct UncertaintySample {
  double gain_left = 1.0, gain_right = 1.0;
  double dead_zone_us = 0.0;
  double friction_scale = 1.0;
  double slip = 0.0;
  double track_width_scale = 1.0;
  double traction_scale = 1.0;
  double wheel_speed_noise_rad_s = 0.0;
  bool IsNominal() const;
};

/// Loads a spec (see config/missions/uncertainty.yaml); unknown keys are errors.
UncertaintySpec LoadUncertainty(const std::string& path);
void ValidateUncertainty(const UncertaintySpec& s, const std::string& where);
/// Draws one sample (uniform in each range); deterministic for the Rng state.
UncertaintySample DrawUncertainty(const UncertaintySpec& spec, Rng& rng);
/// The twin's parameters under a sample (friction, traction; the gains act on the PWM).
TwinParams ApplyToTwin(TwinParams p, const UncertaintySample& s);

}  // namespace ugv
