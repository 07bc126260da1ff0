#pragma once
// A positioning benchmark (docs/data.md, "The positioning benchmark"): a DC
// motor turning an inertial load against viscous, Coulomb and Stribeck
// friction, measured by a position encoder with quantisation and noise. Its
// estimation data is excited by a random-phase multisine; its validation data
// by inputs of other kinds (pulses, steps, a slow triangle) over the same
// travel, so that a model that only fits its own excitation shows it.
//
//   J dw/dt = K u - b w - F(w),   dtheta/dt = w,
//   F(w)    = (F_c + (F_s - F_c) exp(-(w / w_s)^2)) tanh(w / w_e)
//   y       = q round((theta + n) / q),   n ~ N(0, sigma^2)
//
// u [V] held over each sample (zero-order hold), RK4 with `substeps` steps per
// sample; y [rad]. The position is the integral of the speed: an error in a
// model's speed grows into a drift over a long free run.

#include <cstdint>
#include <string>
#include <vector>

namespace ugv {

struct PositioningPlant {
  double gain_n_m_v = 0.05;                    ///< K, torque per volt
  double inertia_kg_m2 = 2e-4;                 ///< J, rotor and load
  double viscous_n_m_s = 2e-3;                 ///< b
  double coulomb_n_m = 0.02;                   ///< F_c
  double stiction_n_m = 0.03;                  ///< F_s, break-away torque
  double stribeck_rad_s = 0.5;                 ///< w_s, decay of stiction into Coulomb friction
  double smoothing_rad_s = 0.05;               ///< w_e, smoothing of sgn(w)
  double quantum_rad = 1.5339807878856412e-3;  ///< q: 4096 counts per revolution
  double noise_rad = 2e-4;                     ///< sigma, before quantisation
};

struct PositioningOptions {
  PositioningPlant plant;
  double sample_time_s = 0.01;
  int substeps = 20;  ///< RK4 steps per sample (h = 0.5 ms: below the friction's stiffness)
  int estimation_experiments = 2;
  int estimation_samples = 4000;  ///< per estimation experiment
  int validation_samples = 2000;  ///< per validation experiment (pulses, steps, triangle)
  double amplitude_v = 3.0;  ///< the multisine's peak (pulses 0.6 of it, steps and triangle 0.4)
  double band_hz = 5.0;      ///< the multisine's band: 0.1 .. band_hz
  std::uint64_t seed = 1;

  /// Throws InputError naming the setting for a value no experiment can use.
  void Validate() const;
};

struct PositioningExperiment {
  std::string name;
  std::string kind;  ///< "multisine", "pulses", "steps", "triangle"
  bool validation = false;
  std::vector<double> time_s, voltage_v, position_rad;
  std::vector<double> speed_rad_s;  ///< the true speed (not in the dataset: for tests)
};

/// Deterministic for the options (seed included).
std::vector<PositioningExperiment> GeneratePositioning(const PositioningOptions& options);

/// The true free run of the plant (noise-free, unquantised) from rest under
/// `voltage_v`: the positions after each sample, and the speeds in `speed`.
std::vector<double> SimulatePositioning(const PositioningPlant& plant, double sample_time_s,
                                        int substeps, const std::vector<double>& voltage_v,
                                        std::vector<double>* speed = nullptr);

/// Writes one CSV per experiment (time_s, voltage_v, position_rad) and
/// DIR/dataset.yaml with the plant and the options as provenance, the directory
/// written whole (WriteDatasetDir: swapped in at once); refuses to replace an
/// existing dataset unless `overwrite`.
void WritePositioningDataset(const std::string& dir, const PositioningOptions& options,
                             bool overwrite = false);

}  // namespace ugv
