// Neural state-space models: exact gradients (against central differences),
// a hidden state recovered from output-only data, the position prior's
// integrator over a whole validation record, reproducibility per seed, the
// model file and the plant.

#include <gtest/gtest.h>

#include <cmath>

#include "test_temp.h"
#include "ugv/core/error.h"
#include "ugv/core/rng.h"
#include "ugv/sysid/identify.h"
#include "ugv/sysid/metrics/metrics.h"
#include "ugv/sysid/ss/ss_family.h"
#include "ugv/sysid/ss/ss_fit.h"

namespace ugv {
namespace {

// ---- gradients

/// Loss of a T-step run from encoded windows, as the fit computes it.
double RunLoss(const SsNet& net, const Eigen::MatrixXd& yn, const Eigen::MatrixXd& un,
               Eigen::Index k, int steps, SsParameters* g) {
  const SsShape& s = net.shape();
  Eigen::VectorXd z(s.encoder_inputs()), anchor(s.nx);
  net.EncoderInputAt(yn, un, k, z, anchor);
  SsTape tape;
  Eigen::MatrixXd x = net.Encode(z, anchor, &tape);
  std::vector<Eigen::MatrixXd> dys;
  double loss = 0.0;
  for (int t = 0; t < steps; ++t) {
    const Eigen::MatrixXd e = net.Output(x, &tape) - yn.row(k + t).transpose();
    loss += e.squaredNorm();
    dys.push_back(2.0 * e);
    if (t + 1 < steps) x = net.Advance(x, un.row(k + t).transpose(), &tape);
  }
  if (!g) return loss;
  Eigen::MatrixXd dx = Eigen::MatrixXd::Zero(s.nx, 1);
  for (int t = steps - 1; t >= 0; --t) {
    const auto st = static_cast<std::size_t>(t);
    if (t + 1 < steps) dx = net.AdvanceBackward(tape, st, un.row(k + t).transpose(), dx, g);
    dx += net.OutputBackward(tape, st, dys[st], g);
  }
  net.EncodeBackward(tape, dx, g);
  return loss;
}

void ExpectExactGradient(SsTime time, bool position) {
  SsShape shape;
  shape.nx = 3, shape.nu = 2, shape.ny = 2, shape.hidden = 5, shape.output_hidden = 3;
  shape.encoder_hidden = 4, shape.window = 3, shape.time = time, shape.step = 0.4;
  shape.priors.position = {position, false};
  SsNet net(shape, 7);
  // Non-zero weights everywhere the structure leaves free.
  Rng rng(3);
  Eigen::VectorXd p = net.params().Flatten();
  const Eigen::VectorXd mask = net.mask().Flatten();
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (mask[i] > 0) p[i] += 0.3 * rng.Normal();
  net.mutable_params().Unflatten(p);
  Eigen::MatrixXd yn(12, 2), un(12, 2);
  for (Eigen::Index t = 0; t < 12; ++t)
    yn.row(t) << rng.Normal(), rng.Normal(), un.row(t) << rng.Normal(), rng.Normal();
  SsParameters g = net.params().ZerosLike();
  RunLoss(net, yn, un, 3, 8, &g);
  const Eigen::VectorXd analytic = g.Flatten();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    SsNet plus = net, minus = net;
    Eigen::VectorXd q = p;
    q[i] += 1e-6, plus.mutable_params().Unflatten(q);
    q[i] -= 2e-6, minus.mutable_params().Unflatten(q);
    const double numeric =
        (RunLoss(plus, yn, un, 3, 8, nullptr) - RunLoss(minus, yn, un, 3, 8, nullptr)) / 2e-6;
    EXPECT_NEAR(analytic[i], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "parameter " << i;
  }
}

TEST(SsNet, ReverseModeGradientIsExactContinuous) {
  ExpectExactGradient(SsTime::kContinuous, false);
}
TEST(SsNet, ReverseModeGradientIsExactDiscreteWithAPosition) {
  ExpectExactGradient(SsTime::kDiscrete, true);
}

TEST(SsNet, PositionPriorFixesTheIntegratorAndTheOutput) {
  SsShape shape;
  shape.nx = 3, shape.ny = 1, shape.nu = 1, shape.priors.position = {true};
  const SsNet net(shape, 1);
  EXPECT_EQ(net.params().A(0, 1), 1.0);  // dx0/dt = x1
  EXPECT_EQ(net.params().A.row(0).sum(), 1.0);
  EXPECT_EQ(net.params().C(0, 0), 1.0);  // y = x0
  EXPECT_EQ(net.params().C.row(0).sum(), 1.0);
  EXPECT_EQ(net.mask().A.row(0).sum(), 0.0);
  EXPECT_EQ(net.mask().Wx.col(0).sum(), 0.0);  // nothing depends on the position
  EXPECT_LT(net.num_free(), net.params().size());
}

// ---- fits on known systems

/// A band-limited random input: a random level held for `hold` samples.
Eigen::MatrixXd HeldNoise(Eigen::Index n, int hold, double amplitude, Rng& rng) {
  Eigen::MatrixXd u(n, 1);
  double level = 0.0;
  for (Eigen::Index t = 0; t < n; ++t) {
    if (t % hold == 0) level = amplitude * rng.Uniform(-1.0, 1.0);
    u(t, 0) = level;
  }
  return u;
}

/// A 2-state nonlinear system whose output is the first state only:
/// x1+ = 0.8 x1 + 0.3 x2, x2+ = -0.3 x1 + 0.7 x2 + 0.6 tanh(1.5 u), y = x1 + noise.
Experiment TwoStateSystem(Eigen::Index n, std::uint64_t seed) {
  Rng rng(seed);
  Experiment e{"e" + std::to_string(seed), HeldNoise(n, 4, 1.5, rng), Eigen::MatrixXd(n, 1), 0, ""};
  double x1 = 0.0, x2 = 0.0;
  for (Eigen::Index t = 0; t < n; ++t) {
    e.y(t, 0) = x1 + 0.005 * rng.Normal();
    const double n1 = 0.8 * x1 + 0.3 * x2,
                 n2 = -0.3 * x1 + 0.7 * x2 + 0.6 * std::tanh(1.5 * e.u(t, 0));
    x1 = n1, x2 = n2;
  }
  return e;
}

Dataset OneExperiment(Experiment e, double ts = 1.0) {
  Dataset d(ts, {{"u", ""}}, {{"y", ""}});
  d.Add(std::move(e));
  return d;
}

SsFitOptions SmallFit() {
  SsFitOptions o;
  o.shape.nx = 2, o.shape.hidden = 8, o.shape.encoder_hidden = 8, o.shape.window = 5;
  o.shape.time = SsTime::kDiscrete;
  o.max_epochs = 150, o.batches_per_epoch = 10, o.learning_rate = 0.01, o.horizon = 30;
  o.starts = 1;
  return o;
}

TEST(SsFit, RecoversAHiddenStateFromOutputOnlyData) {
  const Dataset est = OneExperiment(TwoStateSystem(1500, 11));
  const Dataset val = OneExperiment(TwoStateSystem(800, 12));
  SsFitSummary s;
  const SsModel m = FitSsModel(est, SmallFit(), &s);
  const Eigen::MatrixXd sim = m.Simulate(val.experiments()[0]);
  const Eigen::Index w = m.window();
  const Eigen::VectorXd y = val.experiments()[0].y.col(0).tail(800 - w);
  const double nrmse = Nrmse(y, sim.col(0).tail(800 - w));
  // The linear part alone explains much less: the tanh(u) needs the network.
  EXPECT_LT(nrmse, 0.08) << "epochs " << s.epochs << " kept " << s.best_epoch;
  EXPECT_GT(s.best_epoch, 0);
}

TEST(SsFit, SameSeedSameModelOtherSeedOtherModel) {
  SsFitOptions o = SmallFit();
  o.max_epochs = 3;
  const Dataset est = OneExperiment(TwoStateSystem(400, 5));
  const SsModel a = FitSsModel(est, o, nullptr), b = FitSsModel(est, o, nullptr);
  EXPECT_EQ(a.net().params().Flatten(), b.net().params().Flatten());
  o.seed = 2;
  const SsModel c = FitSsModel(est, o, nullptr);
  EXPECT_NE(a.net().params().Flatten(), c.net().params().Flatten());
  // Starts trained in parallel: the same choice and weights as one after the other.
  o.starts = 3;
  SsFitSummary one, two;
  const SsModel serial = FitSsModel(est, o, &one);
  o.threads = 2;
  const SsModel parallel = FitSsModel(est, o, &two);
  EXPECT_EQ(serial.net().params().Flatten(), parallel.net().params().Flatten());
  EXPECT_EQ(one.best_start, two.best_start);
  EXPECT_EQ(one.start_scores, two.start_scores);
}

/// A motor with viscous and Coulomb friction and a position sensor (1 ms
/// Euler steps inside each 10 ms sample): x = position, v = speed.
Experiment Motor(Eigen::Index n, std::uint64_t seed, int hold, double offset) {
  Rng rng(seed);
  Experiment e{"m" + std::to_string(seed), HeldNoise(n, hold, 3.0, rng), Eigen::MatrixXd(n, 1), 0,
               ""};
  double x = offset, v = 0.0;
  for (Eigen::Index t = 0; t < n; ++t) {
    e.y(t, 0) = x + 1e-4 * rng.Normal();
    for (int i = 0; i < 10; ++i) {
      const double a = 100.0 * e.u(t, 0) - 8.0 * v - 30.0 * std::tanh(v / 0.05);
      x += 1e-3 * v, v += 1e-3 * a;
    }
  }
  return e;
}

TEST(SsFit, PositionOutputStaysOnTheTruthOverAWholeValidationRecord) {
  Dataset est(0.01, {{"voltage_v", "V"}}, {{"position_rad", "rad"}});
  est.Add(Motor(3000, 21, 15, 0.0));
  Dataset val(0.01, {{"voltage_v", "V"}}, {{"position_rad", "rad"}});
  val.Add(Motor(1500, 22, 60, 40.0));  // slower pulses, far from the estimation travel
  SsFitOptions o = SmallFit();
  o.shape.time = SsTime::kContinuous, o.shape.priors.position = {true}, o.shape.step = 0.1;
  o.max_epochs = 120, o.horizon = 60, o.starts = 1;
  const SsModel m = FitSsModel(est, o, nullptr);
  const Eigen::MatrixXd sim = m.Simulate(val.experiments()[0]);
  const Eigen::VectorXd err = (sim - val.experiments()[0].y).col(0);
  const Eigen::VectorXd& y = val.experiments()[0].y.col(0);
  // The travel of the record is tens of radians; the run never drifts off it.
  EXPECT_GT(y.maxCoeff() - y.minCoeff(), 10.0);
  EXPECT_LT(err.cwiseAbs().maxCoeff(), 0.1 * (y.maxCoeff() - y.minCoeff()));
}

// ---- the family: file, plant, options

Dataset TwoByTwo(Eigen::Index n, std::uint64_t seed) {
  Rng rng(seed);
  Dataset d(0.1, {{"pwm_left_us", "us"}, {"pwm_right_us", "us"}},
            {{"omega_left_rad_s", "rad/s"}, {"omega_right_rad_s", "rad/s"}});
  Experiment e{"e", Eigen::MatrixXd::Zero(n, 2), Eigen::MatrixXd::Zero(n, 2), 0, ""};
  e.u.bottomRows(n - 10) << HeldNoise(n - 10, 5, 1000, rng), HeldNoise(n - 10, 7, 1000, rng);
  for (Eigen::Index t = 1; t < n; ++t) e.y.row(t) = 0.7 * e.y.row(t - 1) + 0.003 * e.u.row(t - 1);
  d.Add(std::move(e));
  return d;
}

TEST(SsFamily, FileRoundTripsAndThePlantStepsAsTheFreeRun) {
  IdentifyRequest r;
  r.family = "ss";
  r.options = {{"epochs", "2"}, {"hidden", "4"}, {"encoder-hidden", "3"}, {"output-hidden", "2"}};
  r.data.estimation = TwoByTwo(300, 1);
  const IdentifyResult res = Identify(r);
  ASSERT_EQ(res.model->structure(), "ss");
  const std::string path = test::TempPath("ss_model.json");
  res.Save(path);
  const std::unique_ptr<IdentifiedModel> back = LoadIdentifiedModel(path);
  const Experiment& e = r.data.estimation.experiments()[0];
  EXPECT_EQ(back->Run(e).simulated, res.model->Run(e).simulated);  // bit for bit
  // The data start at rest for the encoder's window: the plant from rest is the free run.
  const Eigen::MatrixXd sim = back->Run(e).simulated;
  std::unique_ptr<PlantModel> plant = back->MakePlant();
  const Eigen::Index w = back->initial_samples();
  for (Eigen::Index t = w; t + 1 < 60; ++t) {
    const WheelSpeeds y = plant->Step({e.u(t, 0), e.u(t, 1)});
    EXPECT_NEAR(y.left_rad_s, sim(t + 1, 0), 1e-12);
    EXPECT_NEAR(y.right_rad_s, sim(t + 1, 1), 1e-12);
  }
}

TEST(SsFamily, BadOptionsAndFilesNameWhatIsWrong) {
  IdentifyRequest r;
  r.family = "ss";
  r.option_prefix = "--";
  r.data.estimation = TwoByTwo(100, 1);
  r.options = {{"positions", "omega_middle"}};
  try {
    Identify(r);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--positions"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("omega_middle"), std::string::npos) << e.what();
  }
  r.options = {{"time", "sideways"}};
  EXPECT_THROW(Identify(r), InputError);
  r.options = {{"epochs", "1"}};
  const IdentifyResult res = Identify(r);
  nlohmann::json j = res.model->ToJson({});
  j["parameters"]["A"] = {1.0, 2.0};
  try {
    IdentifiedModelFromJson(j, "m.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("parameters.A"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ugv
