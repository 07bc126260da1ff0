// The `motor-position` structure on the positioning benchmark: the integrator
// and the hidden speed in the structure, the friction recovered, and a free run
// that follows inputs of another kind than the estimation's.

#include <gtest/gtest.h>

#include "ugv/sim/positioning.h"
#include "ugv/sysid/identify.h"

namespace ugv {
namespace {

RoleSplit PositioningData(const PositioningOptions& o) {
  const std::vector<Channel> in = {{"voltage_v", "V"}}, out = {{"position_rad", "rad"}};
  RoleSplit d{Dataset(o.sample_time_s, in, out), Dataset(o.sample_time_s, in, out), {}};
  for (const PositioningExperiment& e : GeneratePositioning(o)) {
    Experiment x;
    x.name = e.name;
    x.u = Eigen::Map<const Eigen::VectorXd>(e.voltage_v.data(),
                                            static_cast<Eigen::Index>(e.voltage_v.size()));
    x.y = Eigen::Map<const Eigen::VectorXd>(e.position_rad.data(),
                                            static_cast<Eigen::Index>(e.position_rad.size()));
    (e.validation ? d.validation : d.estimation).Add(std::move(x));
  }
  return d;
}

TEST(MotorPosition, RecoversTheFrictionAndFollowsInputsOfAnotherKind) {
  PositioningOptions o;
  o.estimation_samples = 1500;
  o.validation_samples = 800;
  IdentifyRequest r;
  r.data = PositioningData(o);
  r.options = {{"structure", "motor-position"}, {"initial-state", "fit"}};
  const IdentifyResult gb = Identify(r);
  const PositioningPlant& p = o.plant;
  const nlohmann::json& est = gb.summary["estimates"];
  auto value = [&](const char* name) {
    for (const auto& e : est)
      if (e["name"] == name) return e["value"].get<double>();
    ADD_FAILURE() << name;
    return 0.0;
  };
  // The identifiable ratios, from starts 2-2.5x off, within 1 %.
  EXPECT_NEAR(value("gain_per_inertia"), p.gain_n_m_v / p.inertia_kg_m2, 2.5);
  EXPECT_NEAR(value("viscous_per_inertia"), p.viscous_n_m_s / p.inertia_kg_m2, 0.1);
  EXPECT_NEAR(value("coulomb_per_inertia"), p.coulomb_n_m / p.inertia_kg_m2, 1.0);
  EXPECT_NEAR(value("stiction_per_inertia"), p.stiction_n_m / p.inertia_kg_m2, 1.5);
  ASSERT_TRUE(gb.validation.has_value());
  // Within a few encoder counts over every validation record (pulses, steps, triangle),
  // and far below least squares, which does not keep the integrator.
  const double gb_rmse = gb.validation->outputs[0].rmse_simulation;
  EXPECT_LT(gb_rmse, 3.0 * p.quantum_rad);
  EXPECT_LT(gb.free_run_error_ratio[0], kGeneralisationWarnRatio);
  IdentifyRequest arx;
  arx.data = r.data;
  arx.family = "arx";
  arx.options = {{"na", "2"}, {"nb", "2"}, {"nk", "1"}};
  EXPECT_LT(gb_rmse, Identify(arx).validation->outputs[0].rmse_simulation / 3.0);
}

}  // namespace
}  // namespace ugv
