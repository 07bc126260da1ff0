#include "ugv/sysid/narx/sigmoidnet.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "ugv/core/error.h"
#include "ugv/sysid/narx/network_init.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"
#include "ugv/sysid/narx/wavenet.h"

namespace ugv {

SigmoidNetwork::SigmoidNetwork(RegressorProjection p, int units, Eigen::VectorXd theta)
    : Nonlinearity(std::move(p), std::move(theta)), units_(units) {
  UGV_DEMAND(units_ >= 0 && theta_.size() == ParameterCount(projection_.dim(), units_));
  Pack();
}

void SigmoidNetwork::Pack() {
  const int q = projection_.dim(), stride = 2 + q;
  const std::size_t nu = static_cast<std::size_t>(units_);
  packed_a_.resize(nu);
  packed_c_.resize(nu);
  packed_b_.resize(nu * static_cast<std::size_t>(q));
  for (int k = 0; k < units_; ++k) {
    const double* u = theta_.data() + 1 + q + k * stride;
    const std::size_t kk = static_cast<std::size_t>(k);
    packed_a_[kk] = u[0];
    packed_c_[kk] = u[1];
    for (int i = 0; i < q; ++i) packed_b_[static_cast<std::size_t>(i) * nu + kk] = u[2 + i];
  }
}

double SigmoidNetwork::EvaluateValue(const double* x) const {
  const int q = projection_.dim();
  UGV_DEMAND(q <= 256);
  double xq[256];
  Project(x, xq);
  const double* theta = theta_.data();
  double y = theta[0];
  for (int c = 0; c < q; ++c) y += xq[c] * theta[1 + c];
  // Units in blocks, so that the scratch arrays stay on the stack. Per unit
  // the operations and their order are those of the derivative path, except
  // for the exponential.
  constexpr int kBlock = 64;
  double z[kBlock], arg[kBlock], e[kBlock], num[kBlock];
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  for (int k0 = 0; k0 < units_; k0 += kBlock) {
    const int m = std::min(kBlock, units_ - k0);
    const double* coef = packed_a_.data() + k0;  // a_k of this block
    {
      const std::size_t nu = static_cast<std::size_t>(units_);
      const double* pb = packed_b_.data() + k0;
      const double* pc = packed_c_.data() + k0;
      for (int j = 0; j < m; ++j) z[j] = -pc[j];
      for (int i = 0; i < q; ++i) {
        const double xi = xq[i];
        const double* bi = pb + static_cast<std::size_t>(i) * nu;
        for (int j = 0; j < m; ++j) z[j] += xi * bi[j];
      }
    }
    // s = 1/(1+exp(-z)) for z >= 0 and exp(z)/(1+exp(z)) below, as in the
    // derivative path: both from exp(-|z|), which stays finite.
    for (int j = 0; j < m; ++j) arg[j] = -std::abs(z[j]);
    ExpBatch(arg, e, m);
    // Selects of their own loop (see ExpBatch for why).
    for (int j = 0; j < m; ++j) num[j] = z[j] >= 0.0 ? 1.0 : e[j];
    for (int j = 0; j < m; ++j) e[j] = coef[j] * (num[j] / (1.0 + e[j]));
    // Four partial sums: one running sum would make the loop wait for each
    // addition (the order differs from the derivative path's by rounding only).
    int j = 0;
    for (; j + 4 <= m; j += 4) {
      sum[0] += e[j];
      sum[1] += e[j + 1];
      sum[2] += e[j + 2];
      sum[3] += e[j + 3];
    }
    for (; j < m; ++j) sum[j % 4] += e[j];
  }
  return y + ((sum[0] + sum[1]) + (sum[2] + sum[3]));
}

std::string SigmoidNetwork::Describe() const { return fmt::format("sigmoidnet {} units", units_); }

double SigmoidNetwork::Evaluate(const double* theta, const double* x, double* dtheta,
                                double* dx) const {
  // At an explicit theta (the search's) the code below is kept as it was.
  if (theta == theta_.data() && !dtheta && !dx) return EvaluateValue(x);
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

namespace {

/// Logistic ridge units.
class SigmoidUnits final : public NetworkUnits {
 public:
  /// Ridge units through random data points with random directions and slopes.
  std::vector<CandidateUnit> Candidates(const ProjectedRegressors& XQ, int max_candidates,
                                        Rng& rng) const override {
    const int q = static_cast<int>(XQ.cols());
    const double slopes[] = {0.5, 1.0, 2.0, 4.0};
    std::vector<CandidateUnit> out;
    for (int m = 0; m < max_candidates; ++m) {
      Eigen::VectorXd b(q);
      for (int i = 0; i < q; ++i) b(i) = rng.Normal();
      b *= slopes[m % 4] / std::max(b.norm(), 1e-12);
      const int row = rng.UniformInt(0, static_cast<int>(XQ.rows()) - 1);
      const double c = XQ.row(row).dot(b.transpose());
      out.push_back({false, c, b});
    }
    return out;
  }

  double Value(const CandidateUnit& c, const double* xq, int q) const override {
    double z = -c.scalar;
    for (int i = 0; i < q; ++i) z += xq[i] * c.vec[i];
    return z >= 0.0 ? 1.0 / (1.0 + std::exp(-z)) : std::exp(z) / (1.0 + std::exp(z));
  }

  std::unique_ptr<Nonlinearity> Make(RegressorProjection p, int first_group, int units,
                                     Eigen::VectorXd theta) const override {
    UGV_DEMAND(first_group == 0);  // sigmoid units form one group
    return std::make_unique<SigmoidNetwork>(std::move(p), units, std::move(theta));
  }
};

class SigmoidKind final : public NonlinearityKind {
 public:
  std::string name() const override { return "sigmoidnet"; }
  std::string summary() const override {
    return "sigmoid network (MATLAB's idSigmoidNetwork): logistic ridge units";
  }
  std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                         const std::string& where) const override {
    return SigmoidNetwork::FromJson(j, where);
  }
  OutputFit Fit(const OutputFitProblem& p) const override {
    return FitNetworkOutput(p, &units_, true);
  }
  Eigen::Index ParameterCount(int regressors, int units) const override {
    return SigmoidNetwork::ParameterCount(regressors, std::max(units, 0));
  }
  bool has_units() const override { return true; }

 private:
  SigmoidUnits units_;
};

}  // namespace

const NonlinearityKind& SigmoidNetworkKind() {
  static const SigmoidKind kind;
  return kind;
}

}  // namespace ugv
