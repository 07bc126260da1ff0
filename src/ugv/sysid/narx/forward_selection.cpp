#include "ugv/sysid/narx/forward_selection.h"

#include <Eigen/QR>
#include <algorithm>

#include "ugv/core/parallel.h"

namespace ugv {
namespace {

/// Columns per block of the pass over the candidates: a block's columns stay
/// in cache between their update and their product with the next w.
constexpr Eigen::Index kColumnBlock = 4;

/// Blocks of kColumnBlock columns, the last one taking a single leftover
/// column: Eigen computes a product with a one-column block as a dot
/// product, whose sum runs in another order than the matrix-vector product's.
std::vector<Eigen::Index> ColumnBlocks(Eigen::Index cols) {
  std::vector<Eigen::Index> start;
  for (Eigen::Index c = 0; c < cols; c += kColumnBlock) start.push_back(c);
  if (start.size() > 1 && cols - start.back() == 1) start.pop_back();
  start.push_back(cols);
  return start;
}

}  // namespace

std::vector<int> ForwardSelect(
    const Eigen::MatrixXd& base, Eigen::MatrixXd& cand, const Eigen::VectorXd& y, int k,
    const std::function<bool(const std::vector<int>&, const Eigen::VectorXd&)>& on_step,
    int threads) {
  const Eigen::Index n = y.size();
  Eigen::VectorXd r = y;
  if (base.cols() > 0) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(base);
    const Eigen::MatrixXd Qb = qr.householderQ() * Eigen::MatrixXd::Identity(n, base.cols());
    r -= Qb * (Qb.transpose() * y);
    cand.noalias() -= Qb * (Qb.transpose() * cand);
  }
  Eigen::VectorXd norm2 = cand.colwise().squaredNorm().transpose();
  const Eigen::VectorXd norm2_start = norm2;
  Eigen::VectorXd g = cand.transpose() * r;
  std::vector<int> selected;
  std::vector<char> used(static_cast<std::size_t>(cand.cols()), 0);
  // Step s orthogonalises the candidates against its w: cand -= w p with
  // p = w' cand. That update is applied in the pass of the next step, block
  // by block just before the block's product with the next w, so that the
  // candidates are read once per step; per entry the operations are those of
  // the whole-matrix update and product.
  const std::vector<Eigen::Index> blocks = ColumnBlocks(cand.cols());
  const int nblocks = static_cast<int>(blocks.size()) - 1;
  Eigen::VectorXd w_last;  // the pending update, empty when none
  Eigen::RowVectorXd p_last, p(cand.cols());
  auto pass = [&](const Eigen::VectorXd* w) {
    RunParallel(nblocks, threads, [&](int b) {
      const Eigen::Index c0 = blocks[static_cast<std::size_t>(b)];
      const Eigen::Index nc = blocks[static_cast<std::size_t>(b) + 1] - c0;
      auto block = cand.middleCols(c0, nc);
      if (w_last.size() > 0) block.noalias() -= w_last * p_last.segment(c0, nc);
      if (w) p.segment(c0, nc).noalias() = w->transpose() * block;
    });
  };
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
    const Eigen::VectorXd column = w_last.size() > 0
                                       ? Eigen::VectorXd(cand.col(best) - p_last(best) * w_last)
                                       : Eigen::VectorXd(cand.col(best));
    const Eigen::VectorXd w = column / std::sqrt(norm2(best));
    const double wr = w.dot(r);
    r -= wr * w;
    pass(&w);
    w_last = w;
    p_last = p;
    g -= p.transpose() * wr;
    norm2 -= p.cwiseAbs2().transpose();
    if (on_step && !on_step(selected, r)) break;
  }
  if (w_last.size() > 0) pass(nullptr);
  return selected;
}

}  // namespace ugv
