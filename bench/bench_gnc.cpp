// Guidance, control and closed-loop simulation speed (docs/simulation.md).

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "ugv/control/smc.h"
#include "ugv/control/smc_robust.h"
#include "ugv/core/angles.h"
#include "ugv/guidance/apf.h"
#include "ugv/sim/mission.h"
#include "ugv/sim/simulator.h"

namespace {

// One SMC step (eq. 4.4 preset) on a varying input, through the pure step function.
// psi_d sweeps the circle wrapped to (-pi, pi], as the APF's atan2 gives it.
void BM_SmcStep(benchmark::State& state) {
  const ugv::SmcParams p = ugv::SmcEquationPreset();
  ugv::SmcState s = ugv::SmcInitialState(p);
  ugv::ControllerInput in;
  in.pose = {1.0, 0.5, 0.3};
  in.omega_rad_s = 0.05;
  in.v_ref_m_s = 0.4;
  double psi = 0.0;
  for (auto _ : state) {
    psi += 1e-3;
    if (psi > ugv::kPi) psi -= ugv::kTwoPi;
    in.psi_ref_rad = psi;
    ugv::SmcState next;
    benchmark::DoNotOptimize(ugv::SmcStep(p, s, in, &next));
    s = next;
  }
}
BENCHMARK(BM_SmcStep);

// One smc-robust step (tracking mode, virtual vehicle and track loops) on a varying input.
void BM_SmcRobustStep(benchmark::State& state) {
  const ugv::SmcRobustParams p;
  ugv::SmcRobustState s;
  ugv::ControllerInput in;
  in.pose = {1.0, 0.5, 0.3};
  in.v_m_s = 0.2;
  in.omega_rad_s = 0.05;
  in.v_ref_m_s = 0.4;
  double psi = 0.0;
  for (auto _ : state) {
    psi += 1e-3;
    in.psi_ref_rad = 0.3 + 0.2 * std::sin(psi);  // stays within the tracking mode
    in.pose.x_m += 1e-4;
    ugv::SmcRobustState next;
    benchmark::DoNotOptimize(ugv::SmcRobustStep(p, s, in, &next));
    s = next;
  }
}
BENCHMARK(BM_SmcRobustStep);

// One APF evaluation in the four-obstacle mission.
void BM_ApfStep(benchmark::State& state) {
  const ugv::Mission m = ugv::BuiltinMission("obstacles");
  ugv::Pose2 q{2.9, 1.4, 0.4};
  for (auto _ : state) {
    q.x_m += 1e-6;
    benchmark::DoNotOptimize(ugv::ComputeApf(m.apf, q, m.goal_m, m.obstacles));
  }
}
BENCHMARK(BM_ApfStep);

// One closed-loop step on the default plant, obstacles mission: plant + odometry + APF + SMC
// (`planner: none`, the thesis's loop), or with "" the default there: plant + EKF + carrot on
// the planned path + APF + SMC.
void ClosedLoopStep(benchmark::State& state, const std::string& planner) {
  ugv::Mission m = ugv::BuiltinMission("obstacles");
  m.navigation.planner = planner;
  const ugv::PlantSpec spec = ugv::DefaultPlantSpec();
  ugv::ClosedLoopSim sim(m, ugv::MakePlant(spec, {}, 1, m.sample_time_s, m.start),
                         ugv::MakeController("smc"), spec.geometry, {}, 1);
  for (auto _ : state) {
    if (sim.Step(nullptr) != ugv::Termination::kRunning) sim.Reset();  // once per ~330 steps
  }
  state.SetLabel(spec.IsTwin() ? "twin" : "narx");
}
void BM_ClosedLoopStep(benchmark::State& state) { ClosedLoopStep(state, "none"); }
BENCHMARK(BM_ClosedLoopStep);
void BM_ClosedLoopStepWithPlanner(benchmark::State& state) { ClosedLoopStep(state, ""); }
BENCHMARK(BM_ClosedLoopStepWithPlanner);

// The whole obstacle-free mission with smc on the default plant (no trace kept).
void BM_MissionObstacleFree(benchmark::State& state) {
  const ugv::Mission m = ugv::BuiltinMission("obstacle-free");
  ugv::SimOptions o;
  o.plant = ugv::DefaultPlantSpec();
  o.record = false;
  for (auto _ : state) benchmark::DoNotOptimize(ugv::RunMission(m, o).metrics);
  state.SetLabel(o.plant.IsTwin() ? "twin" : "narx");
}
BENCHMARK(BM_MissionObstacleFree)->Unit(benchmark::kMicrosecond);

}  // namespace
