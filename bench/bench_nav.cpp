#include <benchmark/benchmark.h>

#include "ugv/model/kinematics.h"
#include "ugv/navigation/ekf.h"

namespace {

// One filter cycle at 10 Hz as the companion and ekf_node run it: predict, then
// wheel speeds, gyro and magnetometer heading.
void BM_EkfStep(benchmark::State& state) {
  const ugv::EkfParams p = ugv::LoadEkfParams(ugv::DefaultEkfParamsPath());
  ugv::Ekf ekf(p);
  ekf.Reset({});
  const ugv::BodyTwist twist{0.13, 0.05};
  const ugv::WheelSpeeds wheels = ugv::TwistToWheels(p.geometry, twist);
  ugv::Pose2 truth;
  for (auto _ : state) {
    truth = ugv::IntegrateUnicycle(truth, twist, 0.1);
    ekf.Predict(0.1);
    ekf.Correct(ugv::MakeWheelSpeedMeasurement(p.sensors, wheels));
    ekf.Correct(ugv::MakeGyroMeasurement(p.sensors, twist.omega_rad_s));
    ekf.Correct(ugv::MakeHeadingMeasurement(p.sensors, truth.psi_rad));
    benchmark::DoNotOptimize(ekf.state());
  }
}
BENCHMARK(BM_EkfStep);

}  // namespace
