// EKF tests (SPEC §7). Twin-based tests use tests/navigation/twin_run.h; the
// rest drive the filter with synthetic measurements.
#include "ugv/navigation/ekf.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include "test_temp.h"
#include "twin_run.h"
#include "ugv/core/angles.h"
#include "ugv/core/error.h"

namespace ugv {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

EkfParams DefaultParams() { return LoadEkfParams(DefaultEkfParamsPath()); }

double ChiSquareQuantile(double dof, double p) {
  return boost::math::quantile(boost::math::chi_squared(dof), p);
}

// Consistency (Bar-Shalom, Li, Kirubarajan §5.4): over M independent runs the
// ensemble-averaged NEES of an n-state estimate is chi2(n M) / M distributed
// at every step; its time average keeps the mean n and has a smaller spread,
// so the single-step 95 % band is a valid acceptance region for it. The states
// judged are x, y, psi and the gyro bias, whose truth is a point value; the
// filter's v and omega are compared with an instantaneous truth that a PWM step
// outruns within one sample (their NEES is reported in docs/navigation.md).
TEST(EkfTwin, PoseAndBiasNeesInsideChiSquareBand) {
  const EkfParams p = DefaultParams();
  constexpr int kRuns = 20;
  constexpr int kStates = 4;
  double sum = 0.0, sum_full = 0.0, sum_pose = 0.0, sum_sq_pos = 0.0, max_pos = 0.0;
  std::size_t count = 0;
  for (int m = 0; m < kRuns; ++m) {
    const test::TwinRunResult r = test::RunEkfOnTwin(p, 1000 + static_cast<std::uint64_t>(m));
    for (const test::StepRecord& s : r.steps) {
      sum += s.nees_pose_bias;
      sum_full += s.nees;
      sum_pose += s.nees_pose;
      sum_sq_pos += s.position_error_m * s.position_error_m;
      max_pos = std::max(max_pos, s.position_error_m);
    }
    count += r.steps.size();
  }
  const double n = static_cast<double>(count);
  const double mean_nees = sum / n;
  // Reported for docs/navigation.md.
  std::printf(
      "mean NEES over %d runs x %zu steps: (x,y,psi,b) %.3f, (x,y,psi) %.3f, all 6 states %.3f; "
      "position error RMS %.4f m, max %.4f m\n",
      kRuns, count / kRuns, mean_nees, sum_pose / n, sum_full / n, std::sqrt(sum_sq_pos / n),
      max_pos);
  const double lo = ChiSquareQuantile(kStates * kRuns, 0.025) / kRuns;
  const double hi = ChiSquareQuantile(kStates * kRuns, 0.975) / kRuns;
  EXPECT_GT(mean_nees, lo) << "filter pessimistic: mean NEES " << mean_nees;
  EXPECT_LT(mean_nees, hi) << "filter overconfident: mean NEES " << mean_nees;
}

TEST(EkfTwin, PositionErrorStaysBelowThreeCentimetres) {
  const test::TwinRunResult r = test::RunEkfOnTwin(DefaultParams(), 42);
  double worst = 0.0;
  for (const test::StepRecord& s : r.steps) worst = std::max(worst, s.position_error_m);
  EXPECT_LT(worst,
            0.03);  // over a 25 s, ~4.4 m drive at the twin's 0.2 m/s (0.7 % of the distance)
  EXPECT_EQ(r.stats.gated, 0u) << "no consistent measurement may be gated on a clean run";
}

TEST(EkfTwin, EstimatesGyroBiasFromZero) {
  // The twin's gyro starts with a 0.01 rad/s bias and walks; the filter starts at 0.
  const EkfParams p = DefaultParams();
  const TwinParams tp = LoadTwinParams(DefaultTwinParamsPath());
  DevastatorTwin twin(tp, 7);
  twin.Reset();
  Ekf ekf(p);
  ekf.Reset({}, 0.0, 0.0);
  for (const test::PwmSegment& seg : test::MissionLikeSequence()) {
    for (int k = 0; k < static_cast<int>(std::lround(seg.duration_s / 0.1)); ++k) {
      twin.Step(seg.left_us, seg.right_us, 0.1);
      const TwinSensors& z = twin.sensors();
      ekf.PredictTo(z.time_s);
      ekf.Correct(MakeWheelSpeedMeasurement(p.sensors, z.encoder_speed));
      ekf.Correct(MakeGyroMeasurement(p.sensors, z.gyro_rad_s.z()));
      ekf.Correct(MakeHeadingMeasurement(p.sensors, test::CalibratedMagHeading(tp, z.mag_ut)));
    }
  }
  const double err = ekf.state().x(kEkfGyroBias) - twin.truth().gyro_bias_rad_s;
  const double sigma = std::sqrt(ekf.state().P(kEkfGyroBias, kEkfGyroBias));
  EXPECT_LT(std::abs(err), 0.0015);  // 15 % of the initial bias
  EXPECT_LT(std::abs(err), 3.0 * sigma);
  EXPECT_LT(sigma, 0.003) << "bias must have become observable";
}

// ---- Synthetic measurements ---------------------------------------------------

/// Drives the filter along an exact unicycle path with noiseless measurements
/// at 10 Hz; returns the filter.
struct SyntheticRun {
  EkfParams params = DefaultParams();
  Pose2 truth;
  BodyTwist twist{0.1, 0.2};
  double bias_rad_s = 0.0;
  Ekf ekf{params};

  explicit SyntheticRun(Pose2 start) : truth(start) { ekf.Reset(start, 0.0); }
  void Step(double dt = 0.1) {
    truth = IntegrateUnicycle(truth, twist, dt);
    ekf.PredictTo(ekf.state().time_s + dt);
  }
  WheelSpeedMeasurement Wheels() const {
    return MakeWheelSpeedMeasurement(params.sensors, TwistToWheels(params.geometry, twist));
  }
  GyroMeasurement Gyro() const {
    return MakeGyroMeasurement(params.sensors, twist.omega_rad_s + bias_rad_s);
  }
  HeadingMeasurement Heading() const {
    return MakeHeadingMeasurement(params.sensors, truth.psi_rad);
  }
  void CorrectAll() {
    ekf.Correct(Wheels());
    ekf.Correct(Gyro());
    ekf.Correct(Heading());
  }
};

TEST(EkfGating, InjectedOutliersAreRejectedAndLeaveTheStateUntouched) {
  SyntheticRun run({});
  for (int k = 0; k < 30; ++k) {
    run.Step();
    run.CorrectAll();
  }
  const EkfState before = run.ekf.state();
  HeadingMeasurement h = run.Heading();
  h.heading_rad = WrapAngle(h.heading_rad + 1.0);  // 1 rad off: ~60 sigma
  GyroMeasurement g = run.Gyro();
  g.yaw_rate_rad_s += 0.5;
  WheelSpeedMeasurement w = run.Wheels();
  w.speed.left_rad_s += 20.0;
  const CorrectionResult rh = run.ekf.Correct(h);
  const CorrectionResult rg = run.ekf.Correct(g);
  const CorrectionResult rw = run.ekf.Correct(w);
  EXPECT_EQ(rh.status, CorrectionStatus::kGated);
  EXPECT_EQ(rg.status, CorrectionStatus::kGated);
  EXPECT_EQ(rw.status, CorrectionStatus::kGated);
  EXPECT_GT(rh.mahalanobis_sq, run.params.gating.heading_chi2);
  EXPECT_EQ(run.ekf.stats().gated, 3u);
  EXPECT_TRUE(run.ekf.state().x == before.x);  // bit-identical: a gated measurement is not applied
  EXPECT_TRUE(run.ekf.state().P == before.P);
}

TEST(EkfGating, ConsistentMeasurementsPassTheGate) {
  SyntheticRun run({});
  for (int k = 0; k < 50; ++k) {
    run.Step();
    run.CorrectAll();
  }
  EXPECT_EQ(run.ekf.stats().gated, 0u);
  EXPECT_EQ(run.ekf.stats().accepted, 150u);
}

TEST(EkfGating, DisabledGateAppliesAnOutlier) {
  SyntheticRun run({});
  run.params.gating.enabled = false;
  run.ekf = Ekf(run.params);
  run.ekf.Reset({}, 0.0);
  run.Step();
  HeadingMeasurement h = run.Heading();
  h.heading_rad += 1.0;
  EXPECT_EQ(run.ekf.Correct(h).status, CorrectionStatus::kAccepted);
}

TEST(EkfRejection, NonFiniteMeasurementsAreRejectedAndCounted) {
  SyntheticRun run({});
  run.Step();
  run.CorrectAll();
  const EkfState before = run.ekf.state();
  HeadingMeasurement h = run.Heading();
  h.heading_rad = kNaN;
  GyroMeasurement g = run.Gyro();
  g.yaw_rate_rad_s = kInf;
  WheelSpeedMeasurement w = run.Wheels();
  w.right_var_rad2_s2 = kNaN;
  TwistMeasurement t;
  t.twist = {kNaN, 0.0};
  EXPECT_EQ(run.ekf.Correct(h).status, CorrectionStatus::kNonFinite);
  EXPECT_EQ(run.ekf.Correct(g).status, CorrectionStatus::kNonFinite);
  EXPECT_EQ(run.ekf.Correct(w).status, CorrectionStatus::kNonFinite);
  EXPECT_EQ(run.ekf.Correct(t).status, CorrectionStatus::kNonFinite);
  EXPECT_EQ(run.ekf.stats().non_finite, 4u);
  EXPECT_TRUE(run.ekf.state().x == before.x);
  EXPECT_TRUE(run.ekf.state().P == before.P);
  EXPECT_TRUE(run.ekf.state().x.allFinite());
}

TEST(EkfRejection, NonPositiveVarianceIsRejected) {
  SyntheticRun run({});
  HeadingMeasurement h = run.Heading();
  h.var_rad2 = 0.0;
  TwistMeasurement t;
  t.covariance << 1.0, 2.0, 2.0, 1.0;  // not positive definite
  EXPECT_EQ(run.ekf.Correct(h).status, CorrectionStatus::kBadVariance);
  EXPECT_EQ(run.ekf.Correct(t).status, CorrectionStatus::kBadVariance);
  EXPECT_EQ(run.ekf.stats().bad_variance, 2u);
}

TEST(EkfHeading, WrapsAcrossPlusMinusPi) {
  // Start just below +pi turning left: the heading crosses to -pi after ~3 steps.
  SyntheticRun run({0.0, 0.0, kPi - 0.05});
  run.twist = {0.1, 0.3};
  for (int k = 0; k < 40; ++k) {
    run.Step();
    run.CorrectAll();
    const double psi = run.ekf.state().x(kEkfPsi);
    ASSERT_GT(psi, -kPi);
    ASSERT_LE(psi, kPi);
    // The filter starts at rest while the truth already turns: a lag of at
    // most one step of yaw, then it locks on.
    ASSERT_LT(std::abs(AngleDiff(psi, run.truth.psi_rad)), k < 10 ? 0.03 : 1e-3) << "step " << k;
  }
  EXPECT_LT(run.truth.psi_rad, 0.0) << "the test must actually cross the cut";
  EXPECT_EQ(run.ekf.stats().gated, 0u);
}

TEST(EkfHeading, InnovationTakesTheShortWayRound) {
  EkfParams p = DefaultParams();
  EkfState s = MakeInitialEkfState(p, {0.0, 0.0, 3.1});  // prior sigma 0.02 rad
  // -3.13 rad is 0.0532 rad counter-clockwise of 3.1 rad, not 6.23 rad clockwise.
  const CorrectionResult r = EkfCorrect(p, HeadingMeasurement{-3.13, 0.01 * 0.01}, s);
  ASSERT_EQ(r.status, CorrectionStatus::kAccepted);
  EXPECT_NEAR(r.mahalanobis_sq, std::pow(-3.13 + kTwoPi - 3.1, 2) / (0.02 * 0.02 + 0.01 * 0.01),
              1e-9);
  // Gain 0.8: 3.1 + 0.8 * 0.0532 = 3.1426, past +pi, reported wrapped.
  EXPECT_NEAR(s.x(kEkfPsi), WrapAngle(3.1 + 0.8 * (-3.13 + kTwoPi - 3.1)), 1e-12);
  EXPECT_LT(s.x(kEkfPsi), -3.14);
}

// ---- Prediction -----------------------------------------------------------------

TEST(EkfPredict, JacobianMatchesFiniteDifferences) {
  EkfParams p = DefaultParams();
  p.process = {0, 0, 0, 0, 0, 0};  // Q = 0: P' = F P F^T exactly
  EkfState s = MakeInitialEkfState(p, {0.3, -0.2, 0.7});
  s.x(kEkfV) = 0.14;
  s.x(kEkfOmega) = -0.4;
  const double dt = 0.1;
  for (int i = 0; i < kEkfStateSize; ++i) {
    // With P = e_i e_i^T, P' = f_i f_i^T and F(i, i) = 1, so column i of F is P'(:, i).
    EkfState unit = s;
    unit.P = EkfMatrix::Zero();
    unit.P(i, i) = 1.0;
    ASSERT_EQ(EkfPredict(p, dt, unit), PredictStatus::kPredicted);
    const double h = 1e-6;
    EkfState plus = s, minus = s;
    plus.x(i) += h;
    minus.x(i) -= h;
    EkfPredict(p, dt, plus);
    EkfPredict(p, dt, minus);
    EkfVector fd = (plus.x - minus.x) / (2 * h);
    fd(kEkfPsi) = AngleDiff(plus.x(kEkfPsi), minus.x(kEkfPsi)) / (2 * h);
    for (int r = 0; r < kEkfStateSize; ++r)
      EXPECT_NEAR(unit.P(r, i), fd(r), 1e-7) << "F(" << r << "," << i << ")";
  }
}

TEST(EkfPredict, StraightLineIsExact) {
  EkfParams p = DefaultParams();
  EkfState s = MakeInitialEkfState(p, {1.0, 2.0, 0.5});
  s.x(kEkfV) = 0.2;
  EkfPredict(p, 0.1, s);
  EXPECT_NEAR(s.x(kEkfX), 1.0 + 0.02 * std::cos(0.5), 1e-15);
  EXPECT_NEAR(s.x(kEkfY), 2.0 + 0.02 * std::sin(0.5), 1e-15);
}

TEST(EkfPredict, DtIsClampedAndBadDtRejected) {
  Ekf ekf(DefaultParams());
  ekf.Reset({}, 10.0);
  const EkfState before = ekf.state();
  EXPECT_EQ(ekf.Predict(kNaN), PredictStatus::kRejectedDt);
  EXPECT_EQ(ekf.Predict(-0.1), PredictStatus::kRejectedDt);
  EXPECT_EQ(ekf.Predict(kInf), PredictStatus::kRejectedDt);
  EXPECT_TRUE(ekf.state().x == before.x);
  EXPECT_TRUE(ekf.state().P == before.P);
  EXPECT_EQ(ekf.stats().dt_rejected, 3u);
  EXPECT_EQ(ekf.Predict(5.0), PredictStatus::kClamped);
  EXPECT_DOUBLE_EQ(ekf.state().time_s, 10.0 + ekf.params().max_dt_s);
  EXPECT_EQ(ekf.stats().dt_clamped, 1u);
  EXPECT_EQ(ekf.PredictTo(20.0), PredictStatus::kClamped);
  EXPECT_DOUBLE_EQ(ekf.state().time_s, 20.0) << "the clock follows the measurement time";
  EXPECT_EQ(ekf.PredictTo(19.0), PredictStatus::kZeroDt);
  EXPECT_EQ(ekf.stats().late_measurements, 1u);
}

TEST(EkfUpdate, JosephFormKeepsCovarianceSymmetricPositiveDefinite) {
  // Very precise measurements for many steps: the short form (I - K H) P loses
  // symmetry and definiteness under rounding; the Joseph form must not.
  SyntheticRun run({});
  for (int k = 0; k < 5000; ++k) {
    run.Step();
    run.ekf.Correct(HeadingMeasurement{run.truth.psi_rad, 1e-12});
    run.ekf.Correct(GyroMeasurement{run.twist.omega_rad_s, 1e-12});
    WheelSpeedMeasurement w = run.Wheels();
    w.left_var_rad2_s2 = w.right_var_rad2_s2 = 1e-12;
    run.ekf.Correct(w);
  }
  const EkfMatrix& P = run.ekf.state().P;
  EXPECT_LT((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-18);
  const Eigen::SelfAdjointEigenSolver<EkfMatrix> eig(P);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST(EkfUpdate, ExactWheelSpeedsLeaveTheTwistUnchanged) {
  EkfParams p = DefaultParams();
  EkfState s = MakeInitialEkfState(p, {});
  s.x(kEkfV) = 0.12;
  s.x(kEkfOmega) = -0.3;
  const EkfState before = s;
  const WheelSpeeds w = TwistToWheels(p.geometry, {0.12, -0.3});
  EkfCorrect(p, MakeWheelSpeedMeasurement(p.sensors, w), s);
  EXPECT_NEAR(s.x(kEkfV), 0.12, 1e-15);
  EXPECT_NEAR(s.x(kEkfOmega), -0.3, 1e-15);
  EXPECT_LT(s.P(kEkfV, kEkfV), before.P(kEkfV, kEkfV))
      << "a measurement must reduce the uncertainty";
}

TEST(EkfUpdate, TwistMeasurementPullsTowardsTheMeasurement) {
  EkfParams p = DefaultParams();
  EkfState s = MakeInitialEkfState(p, {});
  TwistMeasurement t;
  t.twist = {0.01, 0.01};
  t.covariance = Eigen::Vector2d(0.01 * 0.01, 0.01 * 0.01).asDiagonal();
  // Prior sigma 0.01 on both, measurement sigma 0.01: the estimate goes halfway.
  EXPECT_EQ(EkfCorrect(p, t, s).status, CorrectionStatus::kAccepted);
  EXPECT_NEAR(s.x(kEkfV), 0.005, 1e-12);
  EXPECT_NEAR(s.P(kEkfV, kEkfV), 0.5e-4, 1e-12);
}

// ---- Output and parameters ---------------------------------------------------------

TEST(EkfOutput, CovarianceUsesTheNavMsgsLayout) {
  SyntheticRun run({});
  for (int k = 0; k < 5; ++k) {
    run.Step();
    run.CorrectAll();
  }
  const EkfState& s = run.ekf.state();
  const OdometryEstimate o = ToOdometry(s);
  EXPECT_EQ(o.Cov(o.pose_covariance, 0, 0), s.P(kEkfX, kEkfX));
  EXPECT_EQ(o.Cov(o.pose_covariance, 1, 0), s.P(kEkfY, kEkfX));
  EXPECT_EQ(o.Cov(o.pose_covariance, 5, 5), s.P(kEkfPsi, kEkfPsi));
  EXPECT_EQ(o.Cov(o.pose_covariance, 0, 5), s.P(kEkfX, kEkfPsi));
  EXPECT_EQ(o.Cov(o.pose_covariance, 2, 2), kTwoDUnusedVariance);
  EXPECT_EQ(o.Cov(o.twist_covariance, 0, 0), s.P(kEkfV, kEkfV));
  EXPECT_EQ(o.Cov(o.twist_covariance, 5, 0), s.P(kEkfOmega, kEkfV));
  EXPECT_EQ(o.Cov(o.twist_covariance, 5, 5), s.P(kEkfOmega, kEkfOmega));
  EXPECT_EQ(o.gyro_bias_var_rad2_s2, s.P(kEkfGyroBias, kEkfGyroBias));
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      EXPECT_EQ(o.Cov(o.pose_covariance, r, c), o.Cov(o.pose_covariance, c, r));
  EXPECT_DOUBLE_EQ(o.pose.psi_rad, s.x(kEkfPsi));
}

TEST(EkfParamsFile, DefaultFileMatchesBuiltInDefaults) {
  const EkfParams f = DefaultParams();
  const EkfParams d;
  EXPECT_EQ(f.geometry.track_width_m, d.geometry.track_width_m);
  EXPECT_EQ(f.geometry.wheel_radius_m, d.geometry.wheel_radius_m);
  EXPECT_EQ(f.process.slip_m2_per_m, d.process.slip_m2_per_m);
  EXPECT_EQ(f.process.speed_m2_s3, d.process.speed_m2_s3);
  EXPECT_EQ(f.sensors.heading_rad, d.sensors.heading_rad);
  EXPECT_EQ(f.gating.heading_chi2, d.gating.heading_chi2);
  EXPECT_EQ(f.initial.position_m, d.initial.position_m);
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ugv::test::TempPath(name);
  std::ofstream(path) << text;
  return path;
}

TEST(EkfParamsFile, UnknownKeyIsAnErrorNamingFileAndKey) {
  const std::string path =
      WriteTemp("ekf_unknown.yaml", "process:\n  speed_m2_s3: 0.1\n  sped: 3\n");
  try {
    LoadEkfParams(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sped"), std::string::npos) << e.what();
  }
}

TEST(EkfParamsFile, OutOfRangeValueIsAnErrorNamingTheParameter) {
  const std::string path = WriteTemp("ekf_negative.yaml", "sensors:\n  gyro_rad_s: -0.1\n");
  try {
    LoadEkfParams(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.gyro_rad_s"), std::string::npos) << e.what();
  }
  EkfParams p;
  p.max_dt_s = 0.0;
  EXPECT_THROW(Ekf{p}, InputError);
}

TEST(EkfParamsFile, ImplausiblyLargeValueIsAnErrorNamingTheParameterAndBound) {
  const std::string path = WriteTemp("ekf_huge.yaml", "process:\n  position_m2_s: 1.7e308\n");
  try {
    LoadEkfParams(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "process.position_m2_s = 1.7e+308 is out of range (0 <= x <= 1e+06)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ugv
