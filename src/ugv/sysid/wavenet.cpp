#include "ugv/sysid/wavenet.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/error.h"

namespace ugv {

WaveletNetwork::WaveletNetwork(RegressorProjection p, int scaling_units, int wavelet_units,
                               Eigen::VectorXd theta)
    : Nonlinearity(std::move(p), std::move(theta)),
      scaling_units_(scaling_units),
      wavelet_units_(wavelet_units) {
  UGV_DEMAND(scaling_units_ >= 0 && wavelet_units_ >= 0);
  UGV_DEMAND(theta_.size() == ParameterCount(projection_.dim(), units()));
}

std::string WaveletNetwork::Describe() const {
  return fmt::format("wavenet {} units ({} scaling, {} wavelets)", units(), scaling_units_,
                     wavelet_units_);
}

double WaveletNetwork::Evaluate(const double* theta, const double* x, double* dtheta,
                                double* dx) const {
  const int q = projection_.dim();
  UGV_DEMAND(q <= 256);
  double xq[256];
  double dxq[256];
  Project(x, xq);
  double y = theta[0];
  for (int c = 0; c < q; ++c) y += xq[c] * theta[1 + c];
  if (dtheta) {
    dtheta[0] = 1.0;
    for (int c = 0; c < q; ++c) dtheta[1 + c] = xq[c];
  }
  if (dx)
    for (int c = 0; c < q; ++c) dxq[c] = theta[1 + c];
  const int stride = 2 + q;
  const double qd = static_cast<double>(q);
  const int n_units = units();
  for (int k = 0; k < n_units; ++k) {
    const int base = 1 + q + k * stride;
    const double* u = theta + base;
    const double a = u[0], b = u[1];
    const double* c = u + 2;
    double s = 0.0;
    for (int i = 0; i < q; ++i) {
      const double v = xq[i] - c[i];
      s += v * v;
    }
    const double rho = b * b * s;  // |z|^2 with z = b (xq - c)
    const double e = std::exp(-0.5 * rho);
    const bool scaling = k < scaling_units_;
    const double h = scaling ? e : (qd - rho) * e;
    y += a * h;
    if (!dtheta && !dx) continue;
    const double dh_drho = scaling ? -0.5 * e : -0.5 * e * (2.0 + qd - rho);
    const double g = a * dh_drho;  // dF/drho
    if (dtheta) {
      double* d = dtheta + base;
      d[0] = h;
      d[1] = g * 2.0 * b * s;
      const double w = -2.0 * g * b * b;  // drho/dc_i = -2 b^2 (xq_i - c_i)
      for (int i = 0; i < q; ++i) d[2 + i] = w * (xq[i] - c[i]);
    }
    if (dx) {
      const double w = 2.0 * g * b * b;
      for (int i = 0; i < q; ++i) dxq[i] += w * (xq[i] - c[i]);
    }
  }
  if (dx) BackProject(dxq, dx);
  return y;
}

nlohmann::json WaveletNetwork::ToJson() const {
  nlohmann::json j = ProjectionJson();
  j["type"] = "wavenet";
  const int q = projection_.dim();
  j["offset"] = theta_[0];
  j["linear"] = ugv::ToJson(Eigen::VectorXd(theta_.segment(1, q)));
  auto units_json = [&](int first, int count) {
    nlohmann::json arr = nlohmann::json::array();
    for (int k = first; k < first + count; ++k) {
      const Eigen::Index base = 1 + q + k * unit_size();
      arr.push_back({{"coefficient", theta_[base]},
                     {"dilation", theta_[base + 1]},
                     {"translation", ugv::ToJson(Eigen::VectorXd(theta_.segment(base + 2, q)))}});
    }
    return arr;
  };
  j["scaling"] = units_json(0, scaling_units_);
  j["wavelets"] = units_json(scaling_units_, wavelet_units_);
  return j;
}

std::unique_ptr<WaveletNetwork> WaveletNetwork::FromJson(const nlohmann::json& j,
                                                         const std::string& where) {
  RegressorProjection p = ProjectionFromJson(j, where);
  const int q = p.dim();
  const auto& scaling = JsonField(j, "scaling", where);
  const auto& wavelets = JsonField(j, "wavelets", where);
  if (!scaling.is_array() || !wavelets.is_array())
    throw InputError(fmt::format("{}: 'scaling' and 'wavelets' must be arrays of units", where));
  const int ns = static_cast<int>(scaling.size()), nw = static_cast<int>(wavelets.size());
  Eigen::VectorXd theta(ParameterCount(q, ns + nw));
  theta[0] = JsonNumber(j, "offset", where);
  theta.segment(1, q) = JsonVector(JsonField(j, "linear", where), where + ".linear", q);
  Eigen::Index at = 1 + q;
  for (const auto* group : {&scaling, &wavelets}) {
    const std::string name = group == &scaling ? "scaling" : "wavelets";
    for (std::size_t k = 0; k < group->size(); ++k) {
      const std::string w = fmt::format("{}.{}[{}]", where, name, k);
      theta[at] = JsonNumber((*group)[k], "coefficient", w);
      theta[at + 1] = JsonNumber((*group)[k], "dilation", w);
      theta.segment(at + 2, q) =
          JsonVector(JsonField((*group)[k], "translation", w), w + ".translation", q);
      at += 2 + q;
    }
  }
  return std::make_unique<WaveletNetwork>(std::move(p), ns, nw, std::move(theta));
}

}  // namespace ugv
