#include "ugv/sysid/sigmoidnet.h"

#include <fmt/format.h>

#include <cmath>

#include "ugv/core/error.h"

namespace ugv {

SigmoidNetwork::SigmoidNetwork(RegressorProjection p, int units, Eigen::VectorXd theta)
    : Nonlinearity(std::move(p), std::move(theta)), units_(units) {
  UGV_DEMAND(units_ >= 0 && theta_.size() == ParameterCount(projection_.dim(), units_));
}

std::string SigmoidNetwork::Describe() const { return fmt::format("sigmoidnet {} units", units_); }

double SigmoidNetwork::Evaluate(const double* theta, const double* x, double* dtheta,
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
  for (int k = 0; k < units_; ++k) {
    const int base = 1 + q + k * stride;
    const double* u = theta + base;
    const double a = u[0], c = u[1];
    const double* b = u + 2;
    double z = -c;
    for (int i = 0; i < q; ++i) z += xq[i] * b[i];
    // 1/(1+exp(-z)) written to stay finite for large |z|.
    const double s = z >= 0.0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z));
    y += a * s;
    const double g = a * s * (1.0 - s);  // dF/dz
    if (dtheta) {
      double* d = dtheta + base;
      d[0] = s;
      d[1] = -g;
      for (int i = 0; i < q; ++i) d[2 + i] = g * xq[i];
    }
    if (dx)
      for (int i = 0; i < q; ++i) dxq[i] += g * b[i];
  }
  if (dx) BackProject(dxq, dx);
  return y;
}

nlohmann::json SigmoidNetwork::ToJson() const {
  nlohmann::json j = ProjectionJson();
  j["type"] = "sigmoidnet";
  const int q = projection_.dim();
  j["offset"] = theta_[0];
  j["linear"] = ugv::ToJson(Eigen::VectorXd(theta_.segment(1, q)));
  nlohmann::json arr = nlohmann::json::array();
  for (int k = 0; k < units_; ++k) {
    const Eigen::Index base = 1 + q + k * (2 + q);
    arr.push_back({{"coefficient", theta_[base]},
                   {"translation", theta_[base + 1]},
                   {"dilation", ugv::ToJson(Eigen::VectorXd(theta_.segment(base + 2, q)))}});
  }
  j["units"] = arr;
  return j;
}

std::unique_ptr<SigmoidNetwork> SigmoidNetwork::FromJson(const nlohmann::json& j,
                                                         const std::string& where) {
  RegressorProjection p = ProjectionFromJson(j, where);
  const int q = p.dim();
  const auto& units = JsonField(j, "units", where);
  if (!units.is_array()) throw InputError(fmt::format("{}.units: must be an array", where));
  const int n = static_cast<int>(units.size());
  Eigen::VectorXd theta(ParameterCount(q, n));
  theta[0] = JsonNumber(j, "offset", where);
  theta.segment(1, q) = JsonVector(JsonField(j, "linear", where), where + ".linear", q);
  for (int k = 0; k < n; ++k) {
    const std::string w = fmt::format("{}.units[{}]", where, k);
    const Eigen::Index base = 1 + q + k * (2 + q);
    const auto& u = units[static_cast<std::size_t>(k)];
    theta[base] = JsonNumber(u, "coefficient", w);
    theta[base + 1] = JsonNumber(u, "translation", w);
    theta.segment(base + 2, q) = JsonVector(JsonField(u, "dilation", w), w + ".dilation", q);
  }
  return std::make_unique<SigmoidNetwork>(std::move(p), n, std::move(theta));
}

}  // namespace ugv
