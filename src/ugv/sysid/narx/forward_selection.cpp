#include "ugv/sysid/narx/forward_selection.h"

#include <Eigen/QR>

namespace ugv {

std::vector<int> ForwardSelect(
    const Eigen::MatrixXd& base, Eigen::MatrixXd& cand, const Eigen::VectorXd& y, int k,
    const std::function<bool(const std::vector<int>&, const Eigen::VectorXd&)>& on_step) {
  const Eigen::Index n = y.size();
  Eigen::VectorXd r = y;
  if (base.cols() > 0) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(base);
    const Eigen::MatrixXd Qb = qr.householderQ() * Eigen::MatrixXd::Identity(n, base.cols());
    r -= Qb * (Qb.transpose() * y);
    cand -= Qb * (Qb.transpose() * cand);
  }
  Eigen::VectorXd norm2 = cand.colwise().squaredNorm().transpose();
  const Eigen::VectorXd norm2_start = norm2;
  Eigen::VectorXd g = cand.transpose() * r;
  std::vector<int> selected;
  std::vector<char> used(static_cast<std::size_t>(cand.cols()), 0);
  for (int step = 0; step < k; ++step) {
    int best = -1;
    double best_gain = 0.0;
    for (Eigen::Index m = 0; m < cand.cols(); ++m) {
      if (used[static_cast<std::size_t>(m)] || !(norm2(m) > 1e-8 * norm2_start(m)) ||
          norm2(m) <= 1e-300)
        continue;
      const double gain = g(m) * g(m) / norm2(m);
      if (gain > best_gain) {
        best_gain = gain;
        best = static_cast<int>(m);
      }
    }
    if (best < 0) break;
    used[static_cast<std::size_t>(best)] = 1;
    selected.push_back(best);
    const Eigen::VectorXd w = cand.col(best) / std::sqrt(norm2(best));
    const double wr = w.dot(r);
    r -= wr * w;
    const Eigen::RowVectorXd p = w.transpose() * cand;
    cand.noalias() -= w * p;
    g -= p.transpose() * wr;
    norm2 -= p.cwiseAbs2().transpose();
    if (on_step && !on_step(selected, r)) break;
  }
  return selected;
}

}  // namespace ugv
