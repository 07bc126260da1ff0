#include "ugv/sim/positioning.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "ugv/core/csv.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sim/recording.h"
#include "ugv/sysid/data/manifest.h"

namespace ugv {
namespace {

double Friction(const PositioningPlant& p, double w) {
  const double r = w / p.stribeck_rad_s;
  return (p.coulomb_n_m + (p.stiction_n_m - p.coulomb_n_m) * std::exp(-r * r)) *
         std::tanh(w / p.smoothing_rad_s);
}

// d(theta, w)/dt under the voltage u.
void Derivative(const PositioningPlant& p, double w, double u, double* dtheta, double* dw) {
  *dtheta = w;
  *dw = (p.gain_n_m_v * u - p.viscous_n_m_s * w - Friction(p, w)) / p.inertia_kg_m2;
}

// A random-phase multisine over the band, periodic over the record, scaled to
// the peak `amplitude`.
std::vector<double> Multisine(int n, double ts, double band_hz, double amplitude, Rng& rng) {
  const double f0 = 1.0 / (n * ts);
  const int first = std::max(1, static_cast<int>(std::ceil(0.1 / f0)));
  const int last = std::max(first, static_cast<int>(std::floor(band_hz / f0)));
  std::vector<double> phase;
  for (int k = first; k <= last; ++k) phase.push_back(rng.Uniform(0.0, 2.0 * std::numbers::pi));
  std::vector<double> u(static_cast<std::size_t>(n), 0.0);
  double peak = 0.0;
  for (int t = 0; t < n; ++t) {
    double s = 0.0;
    for (int k = first; k <= last; ++k)
      s += std::sin(2.0 * std::numbers::pi * k * f0 * t * ts +
                    phase[static_cast<std::size_t>(k - first)]);
    u[static_cast<std::size_t>(t)] = s;
    peak = std::max(peak, std::fabs(s));
  }
  for (double& v : u) v *= peak > 0.0 ? amplitude / peak : 0.0;
  return u;
}

// The validation inputs, within the travel the multisines cover: pulses (0.2 s at
// +-0.6 A, alternating, one a second), steps (levels of up to 0.4 A held 0.5 s, the
// lowest below the break-away torque) and a slow triangle (period 4 s, peak 0.4 A).
std::vector<double> ValidationInput(const std::string& kind, int n, double ts, double a) {
  std::vector<double> u(static_cast<std::size_t>(n), 0.0);
  static const double kLevels[] = {0.6, -0.6, 1.0, 0.0, -1.0, 0.3, -0.3, 0.8, -0.8, 0.0};
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    double v = 0.0;
    if (kind == "pulses") {
      const int period = static_cast<int>(std::floor(t));
      v = std::fmod(t, 1.0) < 0.2 ? (period % 2 == 0 ? 0.6 * a : -0.6 * a) : 0.0;
    } else if (kind == "steps") {
      v = 0.4 * a * kLevels[static_cast<std::size_t>(t / 0.5) % std::size(kLevels)];
    } else {  // triangle
      const double phase = std::fmod(t, 4.0) / 4.0;
      v = 0.4 * a * (phase < 0.5 ? 4.0 * phase - 1.0 : 3.0 - 4.0 * phase);
    }
    u[static_cast<std::size_t>(k)] = v;
  }
  return u;
}

PositioningExperiment Measure(const PositioningOptions& o, std::string name, std::string kind,
                              bool validation, std::vector<double> u, Rng& noise) {
  PositioningExperiment e;
  e.name = std::move(name);
  e.kind = std::move(kind);
  e.validation = validation;
  const std::vector<double> theta =
      SimulatePositioning(o.plant, o.sample_time_s, o.substeps, u, &e.speed_rad_s);
  const double q = o.plant.quantum_rad;
  for (std::size_t k = 0; k < u.size(); ++k) {
    e.time_s.push_back(static_cast<double>(k) * o.sample_time_s);
    const double measured = theta[k] + o.plant.noise_rad * noise.Normal();
    e.position_rad.push_back(q > 0.0 ? q * std::round(measured / q) : measured);
  }
  e.voltage_v = std::move(u);
  return e;
}

}  // namespace

void PositioningOptions::Validate() const {
  const PositioningPlant& p = plant;
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError(fmt::format("positioning: {} = {} must be a finite number > 0", name, v));
  };
  positive(p.gain_n_m_v, "gain_n_m_v");
  positive(p.inertia_kg_m2, "inertia_kg_m2");
  positive(p.stribeck_rad_s, "stribeck_rad_s");
  positive(p.smoothing_rad_s, "smoothing_rad_s");
  positive(sample_time_s, "sample_time_s");
  positive(amplitude_v, "amplitude_v");
  positive(band_hz, "band_hz");
  for (const auto& [v, name] : {std::pair{p.viscous_n_m_s, "viscous_n_m_s"},
                                {p.coulomb_n_m, "coulomb_n_m"},
                                {p.stiction_n_m, "stiction_n_m"},
                                {p.quantum_rad, "quantum_rad"},
                                {p.noise_rad, "noise_rad"}})
    if (!(v >= 0.0) || !std::isfinite(v))
      throw InputError(fmt::format("positioning: {} = {} must be a finite number >= 0", name, v));
  if (substeps < 1 || estimation_experiments < 1 || estimation_samples < 100 ||
      validation_samples < 100)
    throw InputError(
        "positioning: substeps >= 1, estimation_experiments >= 1 and at least 100 samples per "
        "experiment");
  if (band_hz >= 0.5 / sample_time_s)
    throw InputError(
        fmt::format("positioning: band_hz = {} must stay below the Nyquist frequency "
                    "{} Hz",
                    band_hz, 0.5 / sample_time_s));
}

std::vector<double> SimulatePositioning(const PositioningPlant& p, double ts, int substeps,
                                        const std::vector<double>& voltage_v,
                                        std::vector<double>* speed) {
  std::vector<double> theta_out;
  if (speed) speed->clear();
  double theta = 0.0, w = 0.0;
  const double h = ts / substeps;
  for (const double u : voltage_v) {
    theta_out.push_back(theta);
    if (speed) speed->push_back(w);
    for (int s = 0; s < substeps; ++s) {  // RK4 under the held voltage
      double a1, b1, a2, b2, a3, b3, a4, b4;
      Derivative(p, w, u, &a1, &b1);
      Derivative(p, w + 0.5 * h * b1, u, &a2, &b2);
      Derivative(p, w + 0.5 * h * b2, u, &a3, &b3);
      Derivative(p, w + h * b3, u, &a4, &b4);
      theta += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
      w += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
    }
  }
  return theta_out;
}

std::vector<PositioningExperiment> GeneratePositioning(const PositioningOptions& o) {
  o.Validate();
  std::vector<PositioningExperiment> out;
  Rng noise(MixSeed(o.seed, 1));
  for (int e = 0; e < o.estimation_experiments; ++e) {
    Rng phases(MixSeed(o.seed, 100 + static_cast<std::uint64_t>(e)));
    out.push_back(Measure(
        o, fmt::format("multisine_{:02d}", e + 1), "multisine", false,
        Multisine(o.estimation_samples, o.sample_time_s, o.band_hz, o.amplitude_v, phases), noise));
  }
  for (const char* kind : {"pulses", "steps", "triangle"})
    out.push_back(Measure(
        o, kind, kind, true,
        ValidationInput(kind, o.validation_samples, o.sample_time_s, o.amplitude_v), noise));
  return out;
}

void WritePositioningDataset(const std::string& dir, const PositioningOptions& o, bool overwrite) {
  namespace fs = std::filesystem;
  CheckDatasetDir(dir, overwrite, "overwriting it must be asked for");  // before generating
  const std::vector<PositioningExperiment> experiments = GeneratePositioning(o);
  WriteDatasetDir(dir, overwrite, "overwriting it must be asked for", [&](const std::string& to) {
    Manifest m;
    m.sample_time_s = o.sample_time_s;
    m.inputs = {{"voltage_v", "V"}};
    m.outputs = {{"position_rad", "rad", "position"}};
    m.has_seed = true;
    m.seed = o.seed;
    for (const PositioningExperiment& e : experiments) {
      const std::string file = e.name + ".csv";
      WriteCsv((fs::path(to) / file).string(), {"time_s", "voltage_v", "position_rad"},
               {e.time_s, e.voltage_v, e.position_rad});
      m.experiments.push_back(
          {e.name, file, e.validation ? ExperimentRole::kValidation : ExperimentRole::kEstimation,
           e.kind});
    }
    const PositioningPlant& p = o.plant;
    // Provenance: the generator's settings and the plant, under `protocol` (docs/data.md).
    m.extra_yaml = fmt::format(
        "protocol:\n  generator: ugv generate positioning\n  substeps: {}\n  amplitude_v: {}\n"
        "  band_hz: {}\n  plant:\n    gain_n_m_v: {}\n    inertia_kg_m2: {}\n"
        "    viscous_n_m_s: {}\n    coulomb_n_m: {}\n    stiction_n_m: {}\n"
        "    stribeck_rad_s: {}\n    smoothing_rad_s: {}\n    quantum_rad: {}\n"
        "    noise_rad: {}\n",
        o.substeps, o.amplitude_v, o.band_hz, p.gain_n_m_v, p.inertia_kg_m2, p.viscous_n_m_s,
        p.coulomb_n_m, p.stiction_n_m, p.stribeck_rad_s, p.smoothing_rad_s, p.quantum_rad,
        p.noise_rad);
    return m;
  });
}

}  // namespace ugv
