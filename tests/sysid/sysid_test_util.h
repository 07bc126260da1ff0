#pragma once
// Small synthetic systems shared by the sysid tests.

#include <fmt/format.h>

#include <Eigen/Core>
#include <functional>

#include "ugv/core/rng.h"
#include "ugv/sysid/data/dataset.h"

namespace ugv::test {

/// A dataset with `experiments` experiments of `n` samples of uniform random
/// inputs in [-amp, amp], outputs from `step(y_prev, u_now, u_prev) -> y`
/// applied for t >= first (rows before stay 0: the system starts at rest).
inline Dataset MakeDataset(
    int experiments, int n, int nu, int ny, std::uint64_t seed, double amp,
    const std::function<Eigen::VectorXd(const Eigen::MatrixXd& u, const Eigen::MatrixXd& y,
                                        Eigen::Index t)>& step,
    int first = 2) {
  std::vector<Channel> in, out;
  for (int k = 0; k < nu; ++k) in.push_back({fmt::format("u{}", k + 1), ""});
  for (int k = 0; k < ny; ++k) out.push_back({fmt::format("y{}", k + 1), ""});
  Dataset d(1.0, in, out);
  Rng rng(seed);
  for (int e = 0; e < experiments; ++e) {
    Experiment x;
    x.name = fmt::format("e{}", e);
    x.u.resize(n, nu);
    x.y = Eigen::MatrixXd::Zero(n, ny);
    for (int t = 0; t < n; ++t)
      for (int k = 0; k < nu; ++k) x.u(t, k) = rng.Uniform(-amp, amp);
    for (int t = first; t < n; ++t) x.y.row(t) = step(x.u, x.y, t).transpose();
    d.Add(std::move(x));
  }
  return d;
}

}  // namespace ugv::test
