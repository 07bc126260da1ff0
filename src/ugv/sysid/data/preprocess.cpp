#include "ugv/sysid/data/preprocess.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "ugv/core/error.h"
#include "ugv/core/yaml_io.h"

namespace ugv {
namespace {

// 1.4826 = 1 / Phi^-1(3/4): the MAD of Gaussian data times this is sigma.
constexpr double kMadToSigma = 1.4826;

double Median(std::vector<double> v) {
  const std::size_t n = v.size();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (n % 2 == 1) return *mid;
  // Even length: mean of the two middle values; the lower one is the largest
  // element of the lower half left by nth_element.
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

void ClipOutliers(Eigen::Ref<Eigen::VectorXd> x, double k) {
  const std::vector<double> v(x.data(), x.data() + x.size());
  const double m = Median(v);
  std::vector<double> dev(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::abs(v[i] - m);
  const double mad = Median(dev);
  if (!(mad > 0.0)) return;
  const double lo = m - k * kMadToSigma * mad, hi = m + k * kMadToSigma * mad;
  for (Eigen::Index t = 0; t < x.size(); ++t) x[t] = std::clamp(x[t], lo, hi);
}

// 2nd-order Butterworth low-pass (bilinear transform, pre-warped), direct
// form II transposed; coefficients as in preprocess.h.
struct Biquad {
  double b0, b1, b2, a1, a2;
  explicit Biquad(double fc_ts) {
    const double k = std::tan(std::numbers::pi * fc_ts);
    const double d = 1.0 + std::numbers::sqrt2 * k + k * k;
    b0 = k * k / d;
    b1 = 2.0 * b0;
    b2 = b0;
    a1 = 2.0 * (k * k - 1.0) / d;
    a2 = (1.0 - std::numbers::sqrt2 * k + k * k) / d;
  }
  // One pass in place, starting from the steady state for a constant input
  // v[0] (DC gain 1: z2 = (b2 - a2) v0, z1 = (b1 - a1) v0 + z2).
  void Run(std::vector<double>& v) const {
    double z2 = (b2 - a2) * v[0];
    double z1 = (b1 - a1) * v[0] + z2;
    for (double& x : v) {
      const double y = b0 * x + z1;
      z1 = b1 * x - a1 * y + z2;
      z2 = b2 * x - a2 * y;
      x = y;
    }
  }
};

void LowPass(Eigen::Ref<Eigen::VectorXd> x, double fc_ts) {
  const Eigen::Index n = x.size();
  if (n < 2) return;
  // One period of the cutoff covers the transient of the filter; 9 samples is
  // scipy's minimum (3 x filter length); more than N - 1 cannot be reflected.
  const Eigen::Index pad = std::min<Eigen::Index>(
      n - 1, std::max<Eigen::Index>(9, static_cast<Eigen::Index>(std::ceil(1.0 / fc_ts))));
  std::vector<double> v(static_cast<std::size_t>(n + 2 * pad));
  for (Eigen::Index j = 0; j < pad; ++j) {
    v[static_cast<std::size_t>(j)] = 2.0 * x[0] - x[pad - j];
    v[static_cast<std::size_t>(n + 2 * pad - 1 - j)] = 2.0 * x[n - 1] - x[n - 1 - pad + j];
  }
  for (Eigen::Index t = 0; t < n; ++t) v[static_cast<std::size_t>(pad + t)] = x[t];
  const Biquad f(fc_ts);
  f.Run(v);
  std::reverse(v.begin(), v.end());
  f.Run(v);
  std::reverse(v.begin(), v.end());
  for (Eigen::Index t = 0; t < n; ++t) x[t] = v[static_cast<std::size_t>(pad + t)];
}

void Detrend(Eigen::Ref<Eigen::VectorXd> x, Preprocessing::Detrend how) {
  const Eigen::Index n = x.size();
  const double mean = x.mean();
  if (how == Preprocessing::Detrend::kConstant || n < 2) {
    x.array() -= mean;
    return;
  }
  // Centred index: the normal equations decouple and stay well conditioned.
  const double tbar = 0.5 * static_cast<double>(n - 1);
  const Eigen::ArrayXd t = Eigen::ArrayXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) - tbar;
  const double slope = (t * (x.array() - mean)).sum() / t.square().sum();
  x.array() -= mean + slope * t;
}

void Apply(Eigen::MatrixXd& m, const Preprocessing& p, double ts) {
  for (Eigen::Index c = 0; c < m.cols(); ++c) {
    auto col = m.col(c);
    if (p.clip_outliers > 0.0) ClipOutliers(col, p.clip_outliers);
    if (p.lowpass_hz > 0.0) LowPass(col, p.lowpass_hz * ts);
    if (p.detrend != Preprocessing::Detrend::kNone) Detrend(col, p.detrend);
  }
}

}  // namespace

std::string ToString(Preprocessing::Detrend d) {
  switch (d) {
    case Preprocessing::Detrend::kNone:
      return "none";
    case Preprocessing::Detrend::kConstant:
      return "constant";
    case Preprocessing::Detrend::kLinear:
      return "linear";
  }
  return "none";
}

Preprocessing::Detrend ParseDetrend(const std::string& word, const std::string& where) {
  if (word == "none") return Preprocessing::Detrend::kNone;
  if (word == "constant") return Preprocessing::Detrend::kConstant;
  if (word == "linear") return Preprocessing::Detrend::kLinear;
  throw InputError(fmt::format("{}: '{}' is not one of none, constant, linear", where, word));
}

void CheckLowpassHz(double hz, double sample_time_s, const std::string& where) {
  if (!std::isfinite(hz) || hz < 0.0)
    throw InputError(
        fmt::format("{}: the cutoff must be a finite number >= 0 Hz (0: off), got {}", where, hz));
  if (hz > 0.0 && sample_time_s > 0.0 && !(hz < 0.5 / sample_time_s))
    throw InputError(fmt::format(
        "{}: the cutoff {} Hz must be below the Nyquist frequency {} Hz (0.5/Ts, Ts = {} s)", where,
        hz, 0.5 / sample_time_s, sample_time_s));
}

void CheckClipOutliers(double k, const std::string& where) {
  if (!std::isfinite(k) || k < 0.0)
    throw InputError(fmt::format(
        "{}: k of median +- k * 1.4826 MAD must be a finite number >= 0 (0: off), got {}", where,
        k));
}

Dataset Preprocess(const Dataset& data, const Preprocessing& p, const std::string& where) {
  CheckLowpassHz(p.lowpass_hz, data.sample_time_s(), where + ": lowpass_hz");
  CheckClipOutliers(p.clip_outliers, where + ": clip_outliers");
  Dataset out = data;
  if (!p.active()) return out;
  for (Experiment& e : out.mutable_experiments()) {
    Apply(e.u, p, data.sample_time_s());
    Apply(e.y, p, data.sample_time_s());
  }
  return out;
}

nlohmann::json PreprocessingToJson(const Preprocessing& p) {
  return {{"detrend", ToString(p.detrend)},
          {"lowpass_hz", p.lowpass_hz},
          {"clip_outliers", p.clip_outliers}};
}

Preprocessing PreprocessingFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(fmt::format("{}: must be an object", where));
  Preprocessing p;
  for (const auto& [key, value] : j.items()) {
    const std::string w = where + "." + key;
    if (key == "detrend") {
      if (!value.is_string()) throw InputError(fmt::format("{}: must be a string", w));
      p.detrend = ParseDetrend(value.get<std::string>(), w);
    } else if (key == "lowpass_hz" || key == "clip_outliers") {
      if (!value.is_number()) throw InputError(fmt::format("{}: must be a number", w));
      const double v = value.get<double>();
      if (key == "lowpass_hz") {
        CheckLowpassHz(v, 0.0, w);
        p.lowpass_hz = v;
      } else {
        CheckClipOutliers(v, w);
        p.clip_outliers = v;
      }
    } else {
      throw InputError(fmt::format(
          "{}: unknown key '{}' (keys: detrend, lowpass_hz, clip_outliers)", where, key));
    }
  }
  return p;
}

std::string Describe(const Preprocessing& p) {
  std::string s;
  auto add = [&s](const std::string& step) { s += (s.empty() ? "" : "; ") + step; };
  if (p.clip_outliers > 0.0)
    add(fmt::format("clip outliers at median +- {} * 1.4826 MAD", FormatDouble(p.clip_outliers)));
  if (p.lowpass_hz > 0.0)
    add(fmt::format("zero-phase low-pass {} Hz (2nd-order Butterworth, forward-backward)",
                    FormatDouble(p.lowpass_hz)));
  if (p.detrend != Preprocessing::Detrend::kNone) add("detrend " + ToString(p.detrend));
  return s.empty() ? "none" : s;
}

}  // namespace ugv
