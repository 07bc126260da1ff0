#pragma once
// Orthogonal forward selection of regression columns (Chen, Billings, Luo
// 1989; Billings 2013 §3.3): greedy modified Gram-Schmidt. At each step every
// remaining candidate p_m is orthogonalised against the columns chosen so far
// (w_m), and the one with the largest error reduction
//
//   ERR_m = (w_m' r)^2 / ((w_m' w_m) (y' y))
//
// is chosen, r being the residual of y after the chosen columns. This is the
// selection behind both the network initialisation (units after a linear part)
// and FROLS (polynomial terms).

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace ugv {

/// Greedy selection of up to `k` columns of `cand` (overwritten: orthogonalised
/// in place) that most reduce the residual of y after the `base` columns (which
/// are always kept; may have no columns). `on_step` is called after each
/// selection with the chosen indices and the residual r; returning false stops.
/// Candidates whose orthogonal part falls below 1e-8 of their norm (numerically
/// dependent on the chosen ones) are never chosen. Each step's pass over the
/// candidates runs in blocks of columns on up to `threads` threads; the result
/// does not depend on their number.
std::vector<int> ForwardSelect(
    const Eigen::MatrixXd& base, Eigen::MatrixXd& cand, const Eigen::VectorXd& y, int k,
    const std::function<bool(const std::vector<int>&, const Eigen::VectorXd&)>& on_step,
    int threads = 1);

}  // namespace ugv
