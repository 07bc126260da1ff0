// The positioning benchmark's generator: deterministic per seed, the friction's
// stick and slip, the quantised sensor, a dataset that loads and fits.

#include "ugv/sim/positioning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/sysid/data/manifest.h"
#include "ugv/sysid/identify.h"

namespace ugv {
namespace {

PositioningOptions Small(std::uint64_t seed = 1) {
  PositioningOptions o;
  o.seed = seed;
  o.estimation_samples = 1000;
  o.validation_samples = 600;
  return o;
}

TEST(Positioning, TheSameSeedGivesTheSameDataAndAnotherSeedOther) {
  const auto a = GeneratePositioning(Small(1)), b = GeneratePositioning(Small(1));
  const auto c = GeneratePositioning(Small(2));
  ASSERT_EQ(a.size(), 5u);  // 2 multisines, pulses, steps, triangle
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].position_rad, b[k].position_rad) << a[k].name;
    EXPECT_EQ(a[k].voltage_v, b[k].voltage_v) << a[k].name;
  }
  EXPECT_NE(a[0].voltage_v, c[0].voltage_v);        // other multisine phases
  EXPECT_EQ(a[2].voltage_v, c[2].voltage_v);        // the validation inputs do not depend on it
  EXPECT_NE(a[2].position_rad, c[2].position_rad);  // the sensor noise does
}

TEST(Positioning, ThePositionSensorIsQuantisedAndFollowsTheTruePosition) {
  const PositioningOptions o = Small();
  const auto experiments = GeneratePositioning(o);
  const double q = o.plant.quantum_rad;
  for (const auto& e : experiments) {
    const std::vector<double> truth =
        SimulatePositioning(o.plant, o.sample_time_s, o.substeps, e.voltage_v);
    for (std::size_t k = 0; k < e.position_rad.size(); ++k) {
      EXPECT_NEAR(e.position_rad[k] / q, std::round(e.position_rad[k] / q), 1e-6) << e.name;
      // Within half a count plus 6 sigma of the noise.
      ASSERT_LE(std::fabs(e.position_rad[k] - truth[k]), 0.5 * q + 6.0 * o.plant.noise_rad)
          << e.name << " sample " << k;
    }
  }
}

TEST(Positioning, BelowTheBreakAwayTorqueTheLoadCreepsAboveItRunsAtTheViscousSpeed) {
  const PositioningPlant p;
  auto final_speed = [&](double u) {
    std::vector<double> speed;
    SimulatePositioning(p, 0.01, 20, std::vector<double>(300, u), &speed);
    return speed.back();
  };
  // K u = 0.025 N m: above Coulomb friction, below the break-away torque: it sticks.
  EXPECT_LT(std::fabs(final_speed(0.5)), 0.2);
  // K u = 0.15 N m: w = (K u - F_c) / b = 65 rad/s after 3 s (time constant J / b = 0.1 s).
  EXPECT_NEAR(final_speed(3.0), (p.gain_n_m_v * 3.0 - p.coulomb_n_m) / p.viscous_n_m_s, 0.1);
  EXPECT_NEAR(final_speed(-3.0), -(p.gain_n_m_v * 3.0 - p.coulomb_n_m) / p.viscous_n_m_s, 0.1);
}

TEST(Positioning, TheDatasetLoadsByRoleAndALinearModelFitsIt) {
  const std::string dir = test::TempPath("positioning");
  std::filesystem::remove_all(dir);
  WritePositioningDataset(dir, Small());
  EXPECT_THROW(WritePositioningDataset(dir, Small()), InputError);  // not overwritten silently
  IdentifyRequest r;
  r.data = LoadManifestData(dir + "/dataset.yaml");
  ASSERT_EQ(r.data.estimation.experiments().size(), 2u);
  ASSERT_EQ(r.data.validation.experiments().size(), 3u);
  EXPECT_EQ(r.data.validation.experiments()[0].name, "pulses");
  EXPECT_EQ(r.data.estimation.inputs()[0].name, "voltage_v");
  EXPECT_EQ(r.data.estimation.outputs()[0].unit, "rad");
  EXPECT_EQ(r.data.estimation.outputs()[0].quantity, "position");  // the prior a model may use
  r.family = "arx";
  r.options = {{"na", "2"}, {"nb", "2"}, {"nk", "1"}};
  const IdentifyResult fit = Identify(r);
  // One step ahead a position is easy (it moves little in 10 ms); the free run on
  // the other inputs is what the benchmark is about.
  EXPECT_GT(fit.estimation.outputs[0].fit_prediction_pct, 95.0);
}

TEST(Positioning, SettingsNoExperimentCanUseAreRefusedByName) {
  PositioningOptions o = Small();
  o.plant.inertia_kg_m2 = 0.0;
  try {
    GeneratePositioning(o);
    FAIL() << "a zero inertia was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("inertia_kg_m2"), std::string::npos) << e.what();
  }
  o = Small();
  o.band_hz = 60.0;  // above the Nyquist frequency at 10 ms
  EXPECT_THROW(GeneratePositioning(o), InputError);
}

}  // namespace
}  // namespace ugv
