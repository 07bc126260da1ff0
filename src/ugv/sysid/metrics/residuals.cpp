#include "ugv/sysid/metrics/residuals.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/error.h"

namespace ugv {
namespace {

// Pooled mean and biased standard deviation of column `col` of the segments'
// matrices selected by `pick`. Two passes, so a constant column gives a
// standard deviation of (nearly) exactly zero rather than a rounding residue
// of the squares' sum.
struct Moments {
  double mean = 0.0;
  double stddev = 0.0;
  bool zero_variance = true;
};

template <typename Pick>
Moments PooledMoments(const std::vector<ResidualSegment>& segments, Eigen::Index col,
                      Eigen::Index n_total, Pick pick) {
  Moments m;
  double sum = 0.0, max_abs = 0.0;
  for (const auto& s : segments) {
    const auto c = pick(s).col(col);
    sum += c.sum();
    if (c.size() > 0) max_abs = std::max(max_abs, c.cwiseAbs().maxCoeff());
  }
  m.mean = sum / static_cast<double>(n_total);
  double ss = 0.0;
  for (const auto& s : segments) ss += (pick(s).col(col).array() - m.mean).square().sum();
  m.stddev = std::sqrt(ss / static_cast<double>(n_total));
  // Relative to the signal's magnitude: the mean of a constant column is off
  // by a few ulps, which leaves deviations of ~1e-16 max_abs, not exactly 0.
  m.zero_variance = m.stddev <= 1e-12 * max_abs;
  return m;
}

// sum_x sum_t (a(t) - ma)(b(t - tau) - mb) / N over pairs inside one segment.
template <typename PickA, typename PickB>
double LaggedCovariance(const std::vector<ResidualSegment>& segments, Eigen::Index col_a,
                        double mean_a, PickA pick_a, Eigen::Index col_b, double mean_b,
                        PickB pick_b, int tau, Eigen::Index n_total) {
  double sum = 0.0;
  const Eigen::Index shift = std::abs(tau);
  for (const auto& s : segments) {
    const auto a = pick_a(s).col(col_a);
    const auto b = pick_b(s).col(col_b);
    const Eigen::Index pairs = a.size() - shift;
    if (pairs <= 0) continue;
    // tau >= 0: a(t) b(t - tau) for t = tau .. n-1; tau < 0: a(t) b(t + |tau|).
    const auto a_part = tau >= 0 ? a.tail(pairs) : a.head(pairs);
    const auto b_part = tau >= 0 ? b.head(pairs) : b.tail(pairs);
    sum += ((a_part.array() - mean_a) * (b_part.array() - mean_b)).sum();
  }
  return sum / static_cast<double>(n_total);
}

LagSummary Summarise(const Eigen::VectorXd& r, int first_index, int tau_of_index0, double bound) {
  LagSummary s;
  for (Eigen::Index k = first_index; k < r.size(); ++k) {
    const double a = std::abs(r(k));
    ++s.tested;
    if (a > bound) ++s.outside;
    if (a > s.max_abs) {
      s.max_abs = a;
      s.max_abs_tau = static_cast<int>(k) + tau_of_index0;
    }
  }
  return s;
}

const Eigen::MatrixXd& PickE(const ResidualSegment& s) { return s.e; }
const Eigen::MatrixXd& PickU(const ResidualSegment& s) { return s.u; }

// null when the residual is constant: the tests have nothing to decide on.
nlohmann::json Verdict(const OutputResiduals& o, bool verdict) {
  return o.residual_zero_variance ? nlohmann::json(nullptr) : nlohmann::json(verdict);
}

std::vector<double> ToVector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

std::vector<ResidualSegment> OneStepResiduals(const NarxModel& model, const Dataset& data) {
  if (data.ny() != model.ny() || data.nu() != model.nu())
    throw InputError(fmt::format("the model has {} inputs and {} outputs, the data {} and {}",
                                 model.nu(), model.ny(), data.nu(), data.ny()));
  const Eigen::Index lag = model.layout().max_lag();
  std::vector<ResidualSegment> segments;
  for (const auto& x : data.experiments()) {
    const Eigen::Index n = x.samples() - lag;
    if (n <= 0) continue;
    ResidualSegment s;
    s.e = x.y.bottomRows(n) - model.Predict(x.u, x.y).bottomRows(n);
    s.u = x.u.bottomRows(n);
    for (int i = 0; i < model.ny(); ++i)
      if (!s.e.col(i).allFinite())
        throw InputError(
            fmt::format("experiment '{}': the one-step prediction of output '{}' is not finite",
                        x.name, data.outputs()[static_cast<std::size_t>(i)].name));
    segments.push_back(std::move(s));
  }
  if (segments.empty())
    throw InputError(fmt::format(
        "too few samples: no experiment is longer than the model's {} initial samples", lag));
  return segments;
}

ResidualAnalysis AnalyseResiduals(const std::vector<ResidualSegment>& segments,
                                  const std::vector<Channel>& inputs,
                                  const std::vector<Channel>& outputs, int max_tau) {
  if (max_tau < 1) throw InputError(fmt::format("residual lags: {} is below 1", max_tau));
  const auto nu = static_cast<Eigen::Index>(inputs.size());
  const auto ny = static_cast<Eigen::Index>(outputs.size());
  ResidualAnalysis r;
  r.max_tau = max_tau;
  for (const auto& s : segments) {
    UGV_DEMAND(s.e.cols() == ny && s.u.cols() == nu && s.e.rows() == s.u.rows());
    r.samples += s.e.rows();
    if (s.e.rows() > 0) ++r.experiments;
  }
  if (r.samples == 0) throw InputError("residual analysis: no samples");
  r.bound_99 = kResidualBoundZ99 / std::sqrt(static_cast<double>(r.samples));

  std::vector<Moments> u_moments;
  for (Eigen::Index k = 0; k < nu; ++k)
    u_moments.push_back(PooledMoments(segments, k, r.samples, PickU));

  for (Eigen::Index i = 0; i < ny; ++i) {
    OutputResiduals o;
    o.output = outputs[static_cast<std::size_t>(i)];
    const Moments me = PooledMoments(segments, i, r.samples, PickE);
    o.residual_mean = me.mean;
    o.residual_std = me.stddev;
    o.residual_zero_variance = me.zero_variance;
    o.autocorrelation = Eigen::VectorXd::Zero(max_tau + 1);
    if (!me.zero_variance) {
      const double var = me.stddev * me.stddev;
      for (int tau = 0; tau <= max_tau; ++tau)
        o.autocorrelation(tau) =
            LaggedCovariance(segments, i, me.mean, PickE, i, me.mean, PickE, tau, r.samples) / var;
    }
    o.whiteness = Summarise(o.autocorrelation, 1, 0, r.bound_99);
    // A constant residual has no correlation to test: no verdict either way.
    o.white = !me.zero_variance && o.whiteness.outside == 0;

    for (Eigen::Index k = 0; k < nu; ++k) {
      CrossCorrelation c;
      c.input = inputs[static_cast<std::size_t>(k)];
      const Moments& mu = u_moments[static_cast<std::size_t>(k)];
      c.input_zero_variance = mu.zero_variance;
      c.r = Eigen::VectorXd::Zero(2 * max_tau + 1);
      if (!me.zero_variance && !mu.zero_variance) {
        const double scale = me.stddev * mu.stddev;
        for (int tau = -max_tau; tau <= max_tau; ++tau)
          c.r(tau + max_tau) =
              LaggedCovariance(segments, i, me.mean, PickE, k, mu.mean, PickU, tau, r.samples) /
              scale;
      }
      c.summary = Summarise(c.r, 0, -max_tau, r.bound_99);
      o.input_dependence.outside += c.summary.outside;
      o.input_dependence.tested += c.summary.tested;
      if (c.summary.max_abs > o.input_dependence.max_abs) {
        o.input_dependence.max_abs = c.summary.max_abs;
        o.input_dependence.max_abs_tau = c.summary.max_abs_tau;
        o.input_dependence_input = static_cast<int>(k);
      }
      o.cross.push_back(std::move(c));
    }
    o.independent_of_inputs = !me.zero_variance && o.input_dependence.outside == 0;
    r.outputs.push_back(std::move(o));
  }
  return r;
}

ResidualAnalysis AnalyseResiduals(const NarxModel& model, const Dataset& data, int max_tau) {
  return AnalyseResiduals(OneStepResiduals(model, data), data.inputs(), data.outputs(), max_tau);
}

nlohmann::json ResidualsToJson(const ResidualAnalysis& r) {
  nlohmann::json outs = nlohmann::json::array();
  for (const auto& o : r.outputs) {
    nlohmann::json cross = nlohmann::json::array();
    for (const auto& c : o.cross)
      cross.push_back({{"input", c.input.name},
                       {"input_zero_variance", c.input_zero_variance},
                       {"tau_first", -r.max_tau},
                       {"values", ToVector(c.r)},
                       {"outside", c.summary.outside},
                       {"max_abs", c.summary.max_abs},
                       {"max_abs_tau", c.summary.max_abs_tau}});
    const auto& in = o.input_dependence;
    outs.push_back(
        {{"name", o.output.name},
         {"unit", o.output.unit},
         {"residual_mean", o.residual_mean},
         {"residual_std", o.residual_std},
         {"residual_zero_variance", o.residual_zero_variance},
         {"autocorrelation", ToVector(o.autocorrelation)},
         {"white", Verdict(o, o.white)},
         {"autocorrelation_outside", o.whiteness.outside},
         {"autocorrelation_max_abs", o.whiteness.max_abs},
         {"autocorrelation_max_abs_tau", o.whiteness.max_abs_tau},
         {"independent_of_inputs", Verdict(o, o.independent_of_inputs)},
         {"cross_correlation_outside", in.outside},
         {"cross_correlation_max_abs", in.max_abs},
         {"cross_correlation_max_abs_tau", in.max_abs_tau},
         {"cross_correlation_max_abs_input",
          o.input_dependence_input < 0
              ? nlohmann::json(nullptr)
              : nlohmann::json(
                    o.cross[static_cast<std::size_t>(o.input_dependence_input)].input.name)},
         {"cross_correlation", cross}});
  }
  return {{"max_tau", r.max_tau},
          {"samples", r.samples},
          {"experiments", r.experiments},
          {"bound_99", r.bound_99},
          {"outputs", outs}};
}

std::string FormatResiduals(const std::string& title, const ResidualAnalysis& r) {
  std::string s =
      fmt::format("{} (one-step, {} samples per output, tau up to {}, 99 % bound +-{:.4f})\n",
                  title, r.samples, r.max_tau, r.bound_99);
  for (const auto& o : r.outputs) {
    if (o.residual_zero_variance) {
      s += fmt::format(
          "  {}: residual constant ({:.4g}, zero variance): correlations reported as 0\n",
          o.output.name, o.residual_mean);
      continue;
    }
    const auto& w = o.whiteness;
    s += fmt::format("  {}: {} ({} of {} lags outside, max |r_ee| {:.3f} at tau {})\n",
                     o.output.name, o.white ? "white" : "not white", w.outside, w.tested, w.max_abs,
                     w.max_abs_tau);
    const auto& d = o.input_dependence;
    std::string where = "-";
    if (o.input_dependence_input >= 0)
      where = fmt::format("{:.3f} ({} at tau {})", d.max_abs,
                          o.cross[static_cast<std::size_t>(o.input_dependence_input)].input.name,
                          d.max_abs_tau);
    std::string constant;
    for (const auto& c : o.cross)
      if (c.input_zero_variance) constant += (constant.empty() ? "" : ", ") + c.input.name;
    s += fmt::format(
        "  {:{}}  {} ({} of {} lags outside, max |r_ue| {}){}\n", "", o.output.name.size(),
        o.independent_of_inputs ? "independent of inputs" : "depends on inputs", d.outside,
        d.tested, where, constant.empty() ? "" : "; constant inputs (reported as 0): " + constant);
  }
  return s;
}

}  // namespace ugv
