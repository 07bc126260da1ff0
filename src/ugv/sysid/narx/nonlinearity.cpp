#include "ugv/sysid/narx/nonlinearity.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include "ugv/core/error.h"
#include "ugv/sysid/narx/network_init.h"
#include "ugv/sysid/narx/nonlinearity_kind.h"

namespace ugv {

RegressorProjection RegressorProjection::Identity(int n) {
  return {Eigen::VectorXd::Zero(n), Eigen::MatrixXd::Identity(n, n)};
}

RegressorProjection RegressorProjection::Pca(const Eigen::MatrixXd& X) {
  UGV_DEMAND(X.rows() > 1);
  RegressorProjection p;
  p.mean = X.colwise().mean().transpose();
  const Eigen::MatrixXd centred = X.rowwise() - p.mean.transpose();
  // Eigen-decomposition of the (small, n x n) covariance; its eigenvectors are
  // the principal directions. Sorted by decreasing variance.
  const Eigen::MatrixXd cov = centred.transpose() * centred / static_cast<double>(X.rows() - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::VectorXd var = eig.eigenvalues().cwiseMax(0.0);
  const double var_max = var.maxCoeff();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index k = var.size() - 1; k >= 0; --k)
    if (var_max > 0.0 && std::sqrt(var(k)) > 1e-9 * std::sqrt(var_max)) keep.push_back(k);
  p.Q.resize(X.cols(), static_cast<Eigen::Index>(keep.size()));
  for (std::size_t c = 0; c < keep.size(); ++c) {
    Eigen::VectorXd v = eig.eigenvectors().col(keep[c]);
    // Fix the sign so that the largest entry is positive: PCA is then unique.
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v(imax) < 0) v = -v;
    p.Q.col(static_cast<Eigen::Index>(c)) = v / std::sqrt(var(keep[c]));
  }
  return p;
}

Eigen::MatrixXd RegressorProjection::Apply(const Eigen::MatrixXd& X) const {
  return (X.rowwise() - mean.transpose()) * Q;
}

void Nonlinearity::set_parameters(const Eigen::VectorXd& theta) {
  UGV_DEMAND(theta.size() == theta_.size());
  theta_ = theta;
  ParametersChanged();
}

void Nonlinearity::EvaluateRows(const double* theta, const double* x, Eigen::Index stride, int rows,
                                double* f, double* dtheta) const {
  const Eigen::Index p = num_parameters();
  for (int t = 0; t < rows; ++t)
    f[t] = Evaluate(theta, x + t * stride, dtheta ? dtheta + t * p : nullptr, nullptr);
}

void Nonlinearity::Project(const double* x, double* xq) const {
  const Eigen::Index n = projection_.Q.rows(), q = projection_.Q.cols();
  // Column by column: Q is column-major, so the inner loop reads it
  // contiguously (the sums keep their order over r).
  const double* mean = projection_.mean.data();
  for (Eigen::Index c = 0; c < q; ++c) {
    const double* qc = projection_.Q.data() + c * n;
    double acc = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) acc += (x[r] - mean[r]) * qc[r];
    xq[c] = acc;
  }
}

void Nonlinearity::BackProject(const double* dxq, double* dx) const {
  const Eigen::Index n = projection_.Q.rows(), q = projection_.Q.cols();
  for (Eigen::Index r = 0; r < n; ++r) {
    double s = 0.0;
    for (Eigen::Index c = 0; c < q; ++c) s += projection_.Q(r, c) * dxq[c];
    dx[r] = s;
  }
}

nlohmann::json Nonlinearity::ProjectionJson() const {
  return {{"mean", ugv::ToJson(projection_.mean)}, {"projection", ugv::ToJson(projection_.Q)}};
}

void Nonlinearity::FoldIntoProjection(const RegressorScaling& s) {
  UGV_DEMAND(s.x_offset.size() == input_dim() && s.x_scale.size() == input_dim());
  UGV_DEMAND((s.x_scale.array() > 0.0).all());
  projection_.mean = s.x_offset + s.x_scale.cwiseProduct(projection_.mean);
  projection_.Q = s.x_scale.cwiseInverse().asDiagonal() * projection_.Q;
}

void Nonlinearity::ScaleLinearOutput(const RegressorScaling& s, int units, int stride) {
  UGV_DEMAND(s.y_scale > 0.0);
  const int q = projection_.dim();
  theta_[0] = s.y_offset + s.y_scale * theta_[0];
  theta_.segment(1, q) *= s.y_scale;
  for (int k = 0; k < units; ++k) theta_[1 + q + k * stride] *= s.y_scale;
}

LinearMap::LinearMap(RegressorProjection p, bool has_offset, Eigen::VectorXd theta)
    : Nonlinearity(std::move(p), std::move(theta)), has_offset_(has_offset) {
  UGV_DEMAND(theta_.size() == projection_.dim() + (has_offset_ ? 1 : 0));
}

double LinearMap::Evaluate(const double* theta, const double* x, double* dtheta, double* dx) const {
  const int q = projection_.dim();
  UGV_DEMAND(q <= 256);
  double xq[256];
  Project(x, xq);
  const int o = has_offset_ ? 1 : 0;
  double y = has_offset_ ? theta[0] : 0.0;
  for (int c = 0; c < q; ++c) y += xq[c] * theta[o + c];
  if (dtheta) {
    if (has_offset_) dtheta[0] = 1.0;
    for (int c = 0; c < q; ++c) dtheta[o + c] = xq[c];
  }
  if (dx) BackProject(theta + o, dx);
  return y;
}

void LinearMap::Rescale(const RegressorScaling& s) {
  const int n = input_dim();
  const bool identity =
      projection_.dim() == n && projection_.mean.isZero(0.0) && projection_.Q.isIdentity(0.0);
  UGV_DEMAND(has_offset_ || s.y_offset == 0.0);
  if (!identity) {
    FoldIntoProjection(s);
    if (has_offset_)
      ScaleLinearOutput(s, 0, 0);
    else
      theta_ *= s.y_scale;
    return;
  }
  // Raw regressors (ARX): keep them raw and fold the scaling into the
  // coefficients, y = y_o + y_s (d + sum_j th_j (x_j - o_j) / s_j), so that
  // the file keeps the A/B polynomials in the data's units.
  UGV_DEMAND(has_offset_ || s.x_offset.isZero(0.0));
  const int o = has_offset_ ? 1 : 0;
  double d = has_offset_ ? theta_[0] : 0.0;
  for (int j = 0; j < n; ++j) {
    const double th = theta_[o + j] / s.x_scale[j];
    d -= th * s.x_offset[j];
    theta_[o + j] = s.y_scale * th;
  }
  if (has_offset_) theta_[0] = s.y_offset + s.y_scale * d;
}

nlohmann::json LinearMap::ToJson() const {
  nlohmann::json j = ProjectionJson();
  j["type"] = "linear";
  j["has_offset"] = has_offset_;
  j["offset"] = has_offset_ ? theta_[0] : 0.0;
  j["linear"] = ugv::ToJson(Eigen::VectorXd(theta_.tail(projection_.dim())));
  return j;
}

std::unique_ptr<LinearMap> LinearMap::FromJson(const nlohmann::json& j, const std::string& where) {
  RegressorProjection p = ProjectionFromJson(j, where);
  const auto& ho = JsonField(j, "has_offset", where);
  if (!ho.is_boolean())
    throw InputError(fmt::format("{}.has_offset: must be true or false", where));
  const bool has_offset = ho.get<bool>();
  const Eigen::VectorXd lin = JsonVector(JsonField(j, "linear", where), where + ".linear", p.dim());
  Eigen::VectorXd theta(lin.size() + (has_offset ? 1 : 0));
  if (has_offset) theta(0) = JsonNumber(j, "offset", where);
  theta.tail(lin.size()) = lin;
  return std::make_unique<LinearMap>(std::move(p), has_offset, std::move(theta));
}

RegressorProjection ProjectionFromJson(const nlohmann::json& j, const std::string& where) {
  RegressorProjection p;
  p.mean = JsonVector(JsonField(j, "mean", where), where + ".mean");
  p.Q = JsonMatrix(JsonField(j, "projection", where), where + ".projection");
  if (p.Q.rows() != p.mean.size() || p.Q.cols() > p.Q.rows() || p.Q.cols() > 256)
    throw InputError(fmt::format("{}: projection is {}x{} for {} regressors", where, p.Q.rows(),
                                 p.Q.cols(), p.mean.size()));
  return p;
}

namespace {

/// The linear map d + xq L on the PCA-projected regressors (no units).
class LinearKind final : public NonlinearityKind {
 public:
  std::string name() const override { return "linear"; }
  std::string summary() const override { return "linear map d + x L (NARX without units)"; }
  std::unique_ptr<Nonlinearity> FromJson(const nlohmann::json& j,
                                         const std::string& where) const override {
    return LinearMap::FromJson(j, where);
  }
  // Least squares on the projected regressors is the optimum: no refinement
  // by prediction (a simulation focus still refines it, fit.h).
  OutputFit Fit(const OutputFitProblem& p) const override {
    return FitNetworkOutput(p, nullptr, false);
  }
  Eigen::Index ParameterCount(int regressors, int) const override { return 1 + regressors; }
};

}  // namespace

const NonlinearityKind& LinearMapKind() {
  static const LinearKind kind;
  return kind;
}

}  // namespace ugv
