// APF forces, references and stuck detection (SPEC §5).

#include "ugv/guidance/apf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/model/kinematics.h"

namespace ugv {
namespace {

TEST(Apf, ForceIsMinusGradientOfPotential) {
  ApfParams p;
  p.eta = 0.05;
  const Vec2 goal{6.0, 3.0};
  const std::vector<Obstacle> obstacles = {{{2.0, 3.5}, 0.0}, {{3.0, 1.0}, 0.1}, {{4.0, 2.5}, 0.0}};
  Rng rng(7);
  int checked = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec2 q{rng.Uniform(0.0, 7.0), rng.Uniform(0.0, 4.0)};
    bool near_kink = std::fabs((q - goal).Norm() - p.d_m) < 1e-3;
    for (const Obstacle& o : obstacles) {
      const double rho = (q - o.position_m).Norm() - o.radius_m;
      near_kink = near_kink || rho < 2.0 * p.min_distance_m || std::fabs(rho - p.rho0_m) < 1e-3;
    }
    if (near_kink)
      continue;  // finite differences across the clamp or a switch are not a gradient check
    const double h = 1e-6;
    const double gx = (Potential(p, {q.x + h, q.y}, goal, obstacles) -
                       Potential(p, {q.x - h, q.y}, goal, obstacles)) /
                      (2 * h);
    const double gy = (Potential(p, {q.x, q.y + h}, goal, obstacles) -
                       Potential(p, {q.x, q.y - h}, goal, obstacles)) /
                      (2 * h);
    const Vec2 f = ComputeApf(p, {q.x, q.y, 0.0}, goal, obstacles).force;
    const double scale = std::max(1.0, std::hypot(gx, gy));
    EXPECT_NEAR(f.x, -gx, 1e-5 * scale) << q.x << "," << q.y;
    EXPECT_NEAR(f.y, -gy, 1e-5 * scale) << q.x << "," << q.y;
    ++checked;
  }
  EXPECT_GT(checked, 400);
}

TEST(Apf, AttractionIsQuadraticInsideDAndConicBeyond) {
  ApfParams p;
  p.k_att = 2.0;
  p.d_m = 1.0;
  const Vec2 inside = AttractiveForce(p, {0.5, 0.0}, {0.0, 0.0});
  EXPECT_NEAR(inside.x, -1.0, 1e-15);  // -K (q - q_g)
  const Vec2 far = AttractiveForce(p, {0.0, 4.0}, {0.0, 0.0});
  EXPECT_NEAR(far.y, -2.0, 1e-15);  // magnitude d K whatever the distance
}

TEST(Apf, RepulsionVanishesBeyondInfluenceAndUsesSurfaceDistance) {
  ApfParams p;
  p.eta = 0.1;
  p.rho0_m = 0.5;
  const Obstacle o{{0.0, 0.0}, 0.2};
  EXPECT_EQ(RepulsiveForce(p, {0.71, 0.0}, o).x, 0.0);  // surface distance 0.51 > rho0
  const Vec2 f = RepulsiveForce(p, {0.45, 0.0}, o);     // rho = 0.25
  EXPECT_NEAR(f.x, 0.1 * (1 / 0.25 - 1 / 0.5) / (0.25 * 0.25), 1e-12);
  EXPECT_EQ(f.y, 0.0);
  const Vec2 v = RepulsiveForce(p, {0.45, 0.0}, o, /*vortex=*/true);
  EXPECT_NEAR(v.y, f.x, 1e-15);  // turned by +90 degrees
}

TEST(Apf, SpeedReferenceFallsWithHeadingError) {
  ApfParams p;
  p.v_max_m_s = 0.4;
  p.theta_rad = 0.5;
  p.h = 2.0;
  const Vec2 goal{1.0, 0.0};
  EXPECT_NEAR(ComputeApf(p, {0, 0, 0.0}, goal, {}).v_ref_m_s, 0.4, 1e-15);
  EXPECT_NEAR(ComputeApf(p, {0, 0, 0.5}, goal, {}).v_ref_m_s, 0.2, 1e-15);  // Delta = theta
  EXPECT_NEAR(ComputeApf(p, {0, 0, -1.0}, goal, {}).v_ref_m_s, 0.4 * 0.25 / 1.25, 1e-15);
  EXPECT_NEAR(ComputeApf(p, {0, 0, 0.0}, {0.0, -1.0}, {}).psi_ref_rad, -M_PI / 2, 1e-15);
}

TEST(Apf, InvalidParametersNameTheField) {
  ApfParams p;
  p.rho0_m = -1.0;
  try {
    ValidateApfParams(p, "mission.yaml: apf");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rho0_m"), std::string::npos);
  }
}

// A symmetric trap: a concave wall of point obstacles across the start-goal
// line. On the line every force points along it and the attraction balances
// the repulsion in front of the wall; off the line the wall's wings push the
// robot back, so it stays in the basin (a local minimum of U).
struct TrapRun {
  StuckVerdict verdict = StuckVerdict::kProgressing;
  double final_distance_m = 0.0;
  double time_s = 0.0;
  int escapes = 0;
};

TrapRun RunTrap(bool escape) {
  ApfParams p;
  p.eta = 0.2;
  p.rho0_m = 1.0;
  StuckParams sp;
  sp.escape = escape;
  const Vec2 goal{4.0, 0.0};
  std::vector<Obstacle> obstacles;
  for (double y = -0.8; y <= 0.81; y += 0.2) obstacles.push_back({{2.0 - 0.3 * y * y, y}, 0.0});
  Pose2 q{0.0, 0.0, 0.0};
  StuckState s;
  TrapRun run;
  for (int k = 0; k < 1200; ++k) {
    const double t = 0.1 * k;
    const double dist = (q.Position() - goal).Norm();
    run.final_distance_m = dist;
    run.time_s = t;
    if (dist <= 0.1) break;
    StuckState next;
    run.verdict = StuckStep(sp, s, t, dist, &next);
    s = next;
    if (run.verdict == StuckVerdict::kStuck) break;
    const ApfReference r =
        ComputeApf(p, q, goal, obstacles, run.verdict == StuckVerdict::kEscaping);
    // An ideal robot that follows the references: v = V_d, heading rate towards psi_d.
    const BodyTwist twist{r.v_ref_m_s * 0.3,
                          std::clamp(AngleDiff(r.psi_ref_rad, q.psi_rad) / 0.5, -1.0, 1.0)};
    q = IntegrateUnicycle(q, twist, 0.1);
  }
  run.escapes = s.escapes;
  return run;
}

TEST(StuckDetector, ReportsLocalMinimumOfSymmetricTrap) {
  const TrapRun run = RunTrap(false);
  EXPECT_EQ(run.verdict, StuckVerdict::kStuck);
  EXPECT_GT(run.final_distance_m, 1.0);  // stopped in front of the obstacle, far from the goal
  EXPECT_LT(run.time_s, 60.0);
}

TEST(StuckDetector, VortexEscapeLeavesTheTrapAndReachesTheGoal) {
  const TrapRun run = RunTrap(true);
  EXPECT_NE(run.verdict, StuckVerdict::kStuck);
  EXPECT_LE(run.final_distance_m, 0.1);
  EXPECT_GE(run.escapes, 1);
}

TEST(StuckDetector, SteadyProgressIsNeverStuck) {
  StuckParams sp;
  StuckState s;
  for (int k = 0; k < 600; ++k) {
    StuckState next;
    EXPECT_EQ(StuckStep(sp, s, 0.1 * k, 60.0 - 0.01 * k, &next), StuckVerdict::kProgressing);
    s = next;
  }
}

}  // namespace
}  // namespace ugv
