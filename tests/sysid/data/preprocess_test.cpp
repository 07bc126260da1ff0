// Preprocessing of identification data (detrend, zero-phase low-pass, outlier
// clipping): each step against its equation, the errors, and `ugv identify`
// with --detrend on the DC motor benchmark.

#include "ugv/sysid/data/preprocess.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "ugv/core/error.h"

namespace ugv {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// One experiment, one input and one output channel holding the same values.
Dataset OneChannel(const Eigen::VectorXd& x, double ts = 1.0) {
  Dataset d(ts, {{"u", ""}}, {{"y", ""}});
  d.Add({"e", x, x, 0.0, ""});
  return d;
}

template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

Eigen::VectorXd Sine(Eigen::Index n, double f_hz, double ts) {
  Eigen::VectorXd x(n);
  for (Eigen::Index t = 0; t < n; ++t)
    x[t] = std::sin(2.0 * std::numbers::pi * f_hz * static_cast<double>(t) * ts);
  return x;
}

// Amplitude of `y` relative to `x` over the middle half (edges left out).
double MiddleGain(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::Index n = x.size(), a = n / 4, m = n / 2;
  return std::sqrt(y.segment(a, m).squaredNorm() / x.segment(a, m).squaredNorm());
}

TEST(Preprocess, ConstantDetrendRemovesAnOffsetExactly) {
  const Eigen::VectorXd x = Sine(400, 0.01, 1.0).array() + 7.25;
  // Two experiments with different offsets: each loses its own mean.
  Dataset d(1.0, {{"u", ""}}, {{"y", ""}});
  d.Add({"a", x, x, 0.0, ""});
  d.Add({"b", x.array() - 20.0, x.array() + 3.0, 0.0, ""});
  Preprocessing p;
  p.detrend = Preprocessing::Detrend::kConstant;
  const Dataset r = Preprocess(d, p, "test");
  const Eigen::VectorXd expected = x.array() - x.mean();
  for (const auto& e : r.experiments()) {
    EXPECT_LT((e.u.col(0) - expected).cwiseAbs().maxCoeff(), 1e-12) << e.name;
    EXPECT_LT((e.y.col(0) - expected).cwiseAbs().maxCoeff(), 1e-12) << e.name;
  }
}

TEST(Preprocess, LinearDetrendRemovesARampExactly) {
  const Eigen::Index n = 500;
  Eigen::VectorXd ramp(n), x(n);
  for (Eigen::Index t = 0; t < n; ++t) {
    ramp[t] = 3.0 - 0.02 * static_cast<double>(t);
    x[t] = ramp[t] + ((t % 2 == 0) ? 0.5 : -0.5);
  }
  Preprocessing p;
  p.detrend = Preprocessing::Detrend::kLinear;
  // A pure ramp becomes zero.
  EXPECT_LT(Preprocess(OneChannel(ramp), p, "t").experiments()[0].y.cwiseAbs().maxCoeff(), 1e-12);
  // Ramp plus a signal: the result is that of the signal alone (detrending is linear).
  const Eigen::VectorXd y = Preprocess(OneChannel(x), p, "t").experiments()[0].y.col(0);
  const Eigen::VectorXd r = Preprocess(OneChannel(x - ramp), p, "t").experiments()[0].y.col(0);
  EXPECT_LT((y - r).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(std::abs(y.mean()), 1e-12);
}

TEST(Preprocess, LowPassPassesASlowSineWithoutPhaseLag) {
  const double ts = 0.1, fc = 0.2;  // Nyquist 5 Hz
  const Eigen::Index n = 3000;
  const Eigen::VectorXd x = Sine(n, fc / 5.0, ts);
  Preprocessing p;
  p.lowpass_hz = fc;
  const Eigen::VectorXd y = Preprocess(OneChannel(x, ts), p, "t").experiments()[0].y.col(0);
  EXPECT_NEAR(MiddleGain(x, y), 1.0, 0.01);
  // Zero phase: the peaks fall on the same samples (period 250 samples).
  for (Eigen::Index start : {500, 1250, 2000}) {
    Eigen::Index px = 0, py = 0;
    x.segment(start, 250).maxCoeff(&px);
    y.segment(start, 250).maxCoeff(&py);
    EXPECT_LE(std::abs(px - py), 1) << "window at " << start;
  }
  // The ends too (odd reflection, steady-state start): within 2 % of the input.
  EXPECT_LT((y - x).cwiseAbs().maxCoeff(), 0.02);
}

TEST(Preprocess, LowPassAttenuatesAFastSine) {
  const double ts = 0.1, fc = 0.2;
  const Eigen::VectorXd x = Sine(3000, 10.0 * fc, ts);
  Preprocessing p;
  p.lowpass_hz = fc;
  const Eigen::VectorXd y = Preprocess(OneChannel(x, ts), p, "t").experiments()[0].y.col(0);
  EXPECT_LT(MiddleGain(x, y), 0.05);
  // |G(f)| = 1 / (1 + (tan(pi f Ts) / tan(pi fc Ts))^4) (preprocess.h).
  const double r =
      std::tan(std::numbers::pi * 10.0 * fc * ts) / std::tan(std::numbers::pi * fc * ts);
  EXPECT_NEAR(MiddleGain(x, y), 1.0 / (1.0 + std::pow(r, 4)), 1e-4);
}

TEST(Preprocess, LowPassKeepsAConstantExactly) {
  Preprocessing p;
  p.lowpass_hz = 0.01;
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(300, -4.5);
  EXPECT_LT((Preprocess(OneChannel(x), p, "t").experiments()[0].y.col(0) - x).cwiseAbs().maxCoeff(),
            1e-12);
  // Very short experiments are handled (reflection shorter than a period).
  for (Eigen::Index n : {1, 2, 3}) {
    const Dataset r = Preprocess(OneChannel(Eigen::VectorXd::LinSpaced(n, 1.0, 2.0)), p, "t");
    EXPECT_TRUE(r.experiments()[0].y.allFinite()) << n;
  }
}

TEST(Preprocess, OutlierClippingClipsTheSpikeToTheBoundOnly) {
  const Eigen::Index n = 501;
  Eigen::VectorXd x = Sine(n, 0.013, 1.0);
  x[250] = 100.0;
  const Eigen::VectorXd before = x;
  // The bound computed independently: median and MAD by sorting.
  std::vector<double> v(x.data(), x.data() + n);
  std::sort(v.begin(), v.end());
  const double med = v[static_cast<std::size_t>(n / 2)];
  std::vector<double> dev(v.size());
  std::transform(v.begin(), v.end(), dev.begin(), [med](double e) { return std::abs(e - med); });
  std::sort(dev.begin(), dev.end());
  const double mad = dev[static_cast<std::size_t>(n / 2)];
  const double k = 3.0, hi = med + k * 1.4826 * mad;
  ASSERT_LT(hi, 100.0);
  ASSERT_LT(med - k * 1.4826 * mad, -1.0);  // the sine itself stays inside the bounds
  ASSERT_GT(hi, 1.0);
  Preprocessing p;
  p.clip_outliers = k;
  const Dataset r = Preprocess(OneChannel(x), p, "t");
  for (const Eigen::MatrixXd* m : {&r.experiments()[0].u, &r.experiments()[0].y}) {
    EXPECT_NEAR((*m)(250, 0), hi, 1e-12);
    for (Eigen::Index t = 0; t < n; ++t)
      if (t != 250) {
        EXPECT_EQ((*m)(t, 0), before[t]) << t;
      }
  }
}

TEST(Preprocess, OutlierClippingLeavesAChannelWithZeroMadAlone) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(100);
  x[10] = 5.0;
  x[60] = -3.0;
  Preprocessing p;
  p.clip_outliers = 2.0;
  EXPECT_EQ(Preprocess(OneChannel(x), p, "t").experiments()[0].y.col(0), x);
}

TEST(Preprocess, ClippingComesBeforeTheFilterAndDetrendingLast) {
  Eigen::VectorXd x = Sine(1000, 0.002, 1.0).array() + 10.0;
  x[500] = 1e4;
  Preprocessing p;
  p.clip_outliers = 3.0;
  p.lowpass_hz = 0.05;
  p.detrend = Preprocessing::Detrend::kConstant;
  const Eigen::VectorXd y = Preprocess(OneChannel(x), p, "t").experiments()[0].y.col(0);
  EXPECT_LT(std::abs(y.mean()), 1e-12);     // detrended after filtering
  EXPECT_LT(y.cwiseAbs().maxCoeff(), 2.0);  // the spike was clipped before it could be smeared
}

TEST(Preprocess, CutoffAtOrAboveNyquistIsAnErrorGivingBothNumbers) {
  const Dataset d = OneChannel(Sine(100, 0.01, 0.1), 0.1);  // Nyquist 5 Hz
  Preprocessing p;
  p.lowpass_hz = 5.0;
  EXPECT_THAT(ErrorOf([&] { Preprocess(d, p, "--lowpass"); }),
              AllOf(HasSubstr("--lowpass"), HasSubstr("5 Hz"), HasSubstr("Nyquist")));
  p.lowpass_hz = 7.5;
  EXPECT_THAT(ErrorOf([&] { Preprocess(d, p, "--lowpass"); }),
              AllOf(HasSubstr("7.5 Hz"), HasSubstr("Nyquist frequency 5 Hz")));
  p.lowpass_hz = 4.9;
  EXPECT_NO_THROW(Preprocess(d, p, "--lowpass"));
}

TEST(Preprocess, NegativeNumbersAndUnknownWordsAreErrors) {
  const Dataset d = OneChannel(Sine(100, 0.01, 1.0));
  Preprocessing p;
  p.lowpass_hz = -1.0;
  EXPECT_THAT(ErrorOf([&] { Preprocess(d, p, "where"); }),
              AllOf(HasSubstr("where: lowpass_hz"), HasSubstr(">= 0"), HasSubstr("-1")));
  p = {};
  p.clip_outliers = -2.0;
  EXPECT_THAT(ErrorOf([&] { Preprocess(d, p, "where"); }),
              AllOf(HasSubstr("where: clip_outliers"), HasSubstr("-2")));
  EXPECT_THAT(
      ErrorOf([] { ParseDetrend("quadratic", "--detrend"); }),
      AllOf(HasSubstr("--detrend"), HasSubstr("'quadratic'"), HasSubstr("none, constant, linear")));
  EXPECT_EQ(ParseDetrend("linear", "x"), Preprocessing::Detrend::kLinear);
}

TEST(Preprocess, JsonRoundTripsAndIsStrict) {
  Preprocessing p;
  p.detrend = Preprocessing::Detrend::kLinear;
  p.lowpass_hz = 0.25;
  p.clip_outliers = 4.0;
  const nlohmann::json j = PreprocessingToJson(p);
  EXPECT_EQ(j["detrend"], "linear");
  EXPECT_EQ(PreprocessingFromJson(j, "m.json: preprocessing"), p);
  EXPECT_EQ(PreprocessingFromJson(nlohmann::json::object(), "m"), Preprocessing{});
  EXPECT_THAT(ErrorOf([] {
                PreprocessingFromJson({{"detrnd", "none"}}, "m.json: preprocessing");
              }),
              AllOf(HasSubstr("m.json: preprocessing"), HasSubstr("unknown key 'detrnd'")));
  EXPECT_THAT(ErrorOf([] {
                PreprocessingFromJson({{"lowpass_hz", -1}}, "m");
              }),
              HasSubstr("m.lowpass_hz"));
  EXPECT_THAT(ErrorOf([] {
                PreprocessingFromJson({{"clip_outliers", "3"}}, "m");
              }),
              HasSubstr("must be a number"));
}

TEST(Preprocess, DescriptionIsOneLine) {
  EXPECT_EQ(Describe(Preprocessing{}), "none");
  Preprocessing p;
  p.detrend = Preprocessing::Detrend::kConstant;
  p.lowpass_hz = 0.05;
  p.clip_outliers = 3;
  const std::string s = Describe(p);
  EXPECT_EQ(s.find('\n'), std::string::npos);
  EXPECT_THAT(s, AllOf(HasSubstr("clip outliers at median +- 3 * 1.4826 MAD"),
                       HasSubstr("low-pass 0.05 Hz"), HasSubstr("detrend constant")));
  EXPECT_LT(s.find("clip"), s.find("low-pass"));  // in the order of application
  EXPECT_LT(s.find("low-pass"), s.find("detrend"));
}

// --- ugv identify / validate with preprocessing flags -----------------------

const std::string kGenerator =
    std::string(UGV_SOURCE_DIR) + "/data/benchmarks/dc_motor_generator/generator_d500.csv";

struct Result {
  int status;
  std::string out;
};

Result RunUgv(const std::string& args, bool with_stderr = false) {
  const std::string cmd =
      std::string(UGV_BIN_DIR) + "/ugv " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

std::string GeneratorArx(const std::string& extra) {
  return "identify --model arx --na 2 --nb 2 --nk 1 --data " + kGenerator +
         " --inputs uEst --outputs yEst --ts 1 --val-data " + kGenerator +
         " --val-inputs uVal --val-outputs yVal --out /dev/null --json " + extra;
}

double ValidationNrmse(const std::string& extra) {
  const Result r = RunUgv(GeneratorArx(extra));
  EXPECT_EQ(r.status, 0) << extra;
  if (r.status != 0) return std::nan("");
  return nlohmann::json::parse(r.out)["validation"]["outputs"][0]["nrmse_simulation"].get<double>();
}

TEST(PreprocessCli, ConstantDetrendingDoesTheInterceptsJob) {
  const double with_detrend = ValidationNrmse("--detrend constant");  // measured 0.426
  EXPECT_TRUE(std::isfinite(with_detrend));
  EXPECT_LT(with_detrend, 0.6);
  // Without an intercept (and without the output saturation that would hide
  // it) the ARX cannot carry the operating point: the free run misses it,
  // measured NRMSE 1.089. Detrending removes the offset from the data instead:
  // measured 0.550, as good as the intercept on raw data (0.562).
  const double raw = ValidationNrmse("--no-intercept --no-output-limits");
  const double detrended = ValidationNrmse("--no-intercept --no-output-limits --detrend constant");
  const double intercept = ValidationNrmse("--no-output-limits");
  EXPECT_GT(raw, 1.0);
  EXPECT_LT(detrended, 0.65);
  EXPECT_NEAR(detrended, intercept, 0.05);
}

TEST(PreprocessCli, ValidateTakesTheSameFlags) {
  const std::string model =
      (std::filesystem::temp_directory_path() / ("ugv_pre_" + std::to_string(getpid()) + ".json"))
          .string();
  std::string args = GeneratorArx("--no-intercept --detrend constant");
  args.replace(args.find("--out /dev/null"), 15, "--out " + model);
  const Result id = RunUgv(args);
  ASSERT_EQ(id.status, 0);
  const double fitted =
      nlohmann::json::parse(id.out)["validation"]["outputs"][0]["nrmse_simulation"].get<double>();
  const std::string data = "--data " + kGenerator +
                           " --inputs uEst --outputs yEst --ts 1 --val-data " + kGenerator +
                           " --val-inputs uVal --val-outputs yVal --json";
  const Result v = RunUgv("validate --model " + model + " " + data + " --detrend constant");
  ASSERT_EQ(v.status, 0);
  EXPECT_NEAR(
      nlohmann::json::parse(v.out)["validation"]["outputs"][0]["nrmse_simulation"].get<double>(),
      fitted, 1e-12);
  std::filesystem::remove(model);
}

TEST(PreprocessCli, BadValuesAreOneLineErrorsNamingTheFlag) {
  const auto first_line = [](const std::string& s) { return s.substr(0, s.find('\n')); };
  Result r = RunUgv(GeneratorArx("--detrend quadratic"), true);
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(first_line(r.out), AllOf(HasSubstr("--detrend"), HasSubstr("'quadratic'")));
  r = RunUgv(GeneratorArx("--lowpass 0.5"), true);  // Ts = 1 s: Nyquist 0.5 Hz
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(first_line(r.out),
              AllOf(HasSubstr("--lowpass"), HasSubstr("0.5 Hz"), HasSubstr("Nyquist")));
  r = RunUgv(GeneratorArx("--clip-outliers -1"), true);
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(first_line(r.out), HasSubstr("--clip-outliers"));
  r = RunUgv(GeneratorArx("--lowpass abc"), true);
  EXPECT_NE(r.status, 0);
  EXPECT_THAT(first_line(r.out), HasSubstr("--lowpass"));
}

}  // namespace
}  // namespace ugv
