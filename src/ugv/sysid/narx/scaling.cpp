#include "ugv/sysid/narx/scaling.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/error.h"

namespace ugv {
namespace {

void ChannelStats(const Dataset& d, bool is_output, int channel, bool centred, double* offset,
                  double* scale) {
  const std::string& name =
      (is_output ? d.outputs() : d.inputs())[static_cast<std::size_t>(channel)].name;
  double sum = 0.0, n = 0.0;
  for (const auto& e : d.experiments()) {
    const auto col = (is_output ? e.y : e.u).col(channel);
    sum += col.sum();
    n += static_cast<double>(col.size());
  }
  const double mean = n > 0.0 ? sum / n : 0.0;
  double ss = 0.0;
  for (const auto& e : d.experiments()) {
    const auto col = (is_output ? e.y : e.u).col(channel);
    ss += centred ? (col.array() - mean).square().sum() : col.squaredNorm();
  }
  const double spread = n > 0.0 ? std::sqrt(ss / n) : 0.0;
  if (!std::isfinite(mean) || !std::isfinite(spread))
    throw InputError(fmt::format(
        "{} '{}': values too large to scale (their mean or spread is not a finite number)",
        is_output ? "output" : "input", name));
  *offset = centred ? mean : 0.0;
  if (spread > 1e-12 * std::max(1.0, std::abs(mean)))
    *scale = spread;
  else
    *scale = std::abs(mean) > 0.0 ? std::abs(mean) : 1.0;
}

}  // namespace

ChannelScaling ChannelScaling::Estimate(const Dataset& d, bool centred) {
  ChannelScaling s = Identity(d);
  for (int k = 0; k < d.nu(); ++k)
    ChannelStats(d, false, k, centred, &s.u_offset[k], &s.u_scale[k]);
  for (int i = 0; i < d.ny(); ++i) ChannelStats(d, true, i, centred, &s.y_offset[i], &s.y_scale[i]);
  return s;
}

ChannelScaling ChannelScaling::Identity(const Dataset& d) {
  return {Eigen::VectorXd::Zero(d.nu()), Eigen::VectorXd::Ones(d.nu()),
          Eigen::VectorXd::Zero(d.ny()), Eigen::VectorXd::Ones(d.ny())};
}

Dataset ChannelScaling::Apply(const Dataset& d) const {
  UGV_DEMAND(d.nu() == u_offset.size() && d.ny() == y_offset.size());
  Dataset out(d.sample_time_s(), d.inputs(), d.outputs());
  for (Experiment e : d.experiments()) {
    e.u = (e.u.rowwise() - u_offset.transpose()).array().rowwise() / u_scale.transpose().array();
    e.y = (e.y.rowwise() - y_offset.transpose()).array().rowwise() / y_scale.transpose().array();
    out.Add(std::move(e));
  }
  return out;
}

RegressorScaling ChannelScaling::ForOutput(const RegressorLayout& layout, int output) const {
  const auto& terms = layout.terms(output);
  RegressorScaling s;
  s.x_offset.resize(static_cast<Eigen::Index>(terms.size()));
  s.x_scale.resize(static_cast<Eigen::Index>(terms.size()));
  for (std::size_t c = 0; c < terms.size(); ++c) {
    const auto& t = terms[c];
    const auto k = static_cast<Eigen::Index>(c);
    s.x_offset[k] = t.is_output ? y_offset[t.channel] : u_offset[t.channel];
    s.x_scale[k] = t.is_output ? y_scale[t.channel] : u_scale[t.channel];
  }
  s.y_offset = y_offset[output];
  s.y_scale = y_scale[output];
  return s;
}

NarxModel ChannelScaling::Unapply(NarxModel scaled) const {
  for (int i = 0; i < scaled.ny(); ++i)
    scaled.mutable_map(i).Rescale(ForOutput(scaled.layout(), i));
  auto unscale = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return y_offset + y_scale.cwiseProduct(v);
  };
  if (!scaled.limits().empty())
    scaled.set_limits({unscale(scaled.limits().lo), unscale(scaled.limits().hi)});
  if (!scaled.envelope().empty())
    scaled.set_envelope({unscale(scaled.envelope().lo), unscale(scaled.envelope().hi)});
  return scaled;
}

}  // namespace ugv
